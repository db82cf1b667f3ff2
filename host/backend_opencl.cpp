#include "host/backend_opencl.h"

#include "host/backend_tbb.h"
#include "host/error.h"

#include "kernel_sources.h"

#include <CL/cl.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>

namespace hs {

namespace {

void check(cl_int err, const char* what) {
  if (err != CL_SUCCESS)
    throw Error(std::string("OpenCL: ") + what + " failed (error " + std::to_string(err) + ")");
}

std::string platformString(cl_platform_id p, cl_platform_info what) {
  size_t n = 0;
  clGetPlatformInfo(p, what, 0, nullptr, &n);
  std::string s(n, '\0');
  clGetPlatformInfo(p, what, n, s.data(), nullptr);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

std::string deviceString(cl_device_id d, cl_device_info what) {
  size_t n = 0;
  clGetDeviceInfo(d, what, 0, nullptr, &n);
  std::string s(n, '\0');
  clGetDeviceInfo(d, what, n, s.data(), nullptr);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

template <typename T> T deviceValue(cl_device_id d, cl_device_info what) {
  T v{};
  clGetDeviceInfo(d, what, sizeof v, &v, nullptr);
  return v;
}

struct FlatDevice {
  cl_platform_id platform;
  cl_device_id device;
};

std::vector<FlatDevice> allDevices() {
  std::vector<FlatDevice> out;
  cl_uint np = 0;
  if (clGetPlatformIDs(0, nullptr, &np) != CL_SUCCESS || np == 0) return out;
  std::vector<cl_platform_id> platforms(np);
  clGetPlatformIDs(np, platforms.data(), nullptr);
  for (cl_platform_id p : platforms) {
    cl_uint nd = 0;
    if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &nd) != CL_SUCCESS) continue;
    std::vector<cl_device_id> devices(nd);
    clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, nd, devices.data(), nullptr);
    for (cl_device_id d : devices) out.push_back({p, d});
  }
  return out;
}

// Work-group sizes. Surfaces: a multiple of the 16 float lanes PoCL vectorizes across on
// AVX-512. Control nets: one pose per work-group; the kernel is branchy, works on private
// arrays of structs and does not gain from work-item vectorization (measured 1, 4, 8, 16, 32:
// 1 was fastest, within noise of 4).
constexpr size_t kNetsGroup = 1;
constexpr size_t kSurfacesGroup = 64;

// A cl_mem that releases itself (error paths included).
struct Mem {
  cl_mem m = nullptr;
  ~Mem() {
    if (m) clReleaseMemObject(m);
  }
};

} // namespace

std::vector<ClDeviceInfo> listClDevices() {
  std::vector<ClDeviceInfo> out;
  int index = 0;
  for (const FlatDevice& fd : allDevices()) {
    cl_device_type type = deviceValue<cl_device_type>(fd.device, CL_DEVICE_TYPE);
    out.push_back({index++, platformString(fd.platform, CL_PLATFORM_NAME),
                   deviceString(fd.device, CL_DEVICE_NAME),
                   (type & CL_DEVICE_TYPE_CPU)           ? "CPU"
                   : (type & CL_DEVICE_TYPE_GPU)         ? "GPU"
                   : (type & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator"
                                                         : "other",
                   deviceValue<cl_uint>(fd.device, CL_DEVICE_MAX_COMPUTE_UNITS),
                   deviceValue<cl_uint>(fd.device, CL_DEVICE_PREFERRED_VECTOR_WIDTH_FLOAT),
                   deviceValue<cl_uint>(fd.device, CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT)});
  }
  return out;
}

int defaultClDevice() {
  if (const char* env = std::getenv("HANDSYNTH_CL_DEVICE")) {
    char* end = nullptr;
    long v = std::strtol(env, &end, 10);
    if (end == env || *end != '\0' || v < 0)
      throw Error(std::string("HANDSYNTH_CL_DEVICE: not a device index: '") + env + "'");
    return int(v);
  }
  return 0;
}

struct ClBackend::Impl {
  cl_context context = nullptr;
  cl_command_queue queue = nullptr;
  cl_program program = nullptr;
  cl_kernel k_nets = nullptr, k_surfaces = nullptr;
  Mem basis, dbasis;
  // The rig is per run: uploaded once and again only if a caller passes a different one.
  Mem rig;
  HsRig rig_host{};
  int tess = 0;
  size_t vertex_count = 0;
  std::string device_name;
  double build_seconds = 0;

  ~Impl() {
    if (k_nets) clReleaseKernel(k_nets);
    if (k_surfaces) clReleaseKernel(k_surfaces);
    if (program) clReleaseProgram(program);
    if (queue) clReleaseCommandQueue(queue);
    if (context) clReleaseContext(context);
  }

  // A buffer over caller memory: PoCL's CPU device uses the host pointer in place (no copy).
  Mem wrap(void* host, size_t bytes, cl_mem_flags access) {
    Mem mem;
    cl_int err;
    mem.m = clCreateBuffer(context, access | CL_MEM_USE_HOST_PTR, bytes, host, &err);
    check(err, "clCreateBuffer");
    return mem;
  }

  // Map + unmap makes the device's writes visible in the host pointer (a no-op copy on PoCL).
  void syncToHost(const Mem& mem, size_t bytes) {
    cl_int err;
    void* p =
        clEnqueueMapBuffer(queue, mem.m, CL_TRUE, CL_MAP_READ, 0, bytes, 0, nullptr, nullptr, &err);
    check(err, "clEnqueueMapBuffer");
    check(clEnqueueUnmapMemObject(queue, mem.m, p, 0, nullptr, nullptr), "clEnqueueUnmapMemObject");
  }
};

ClBackend::ClBackend(int device_index, const Topology& topo, const std::string& source_suffix)
    : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  std::vector<FlatDevice> devices = allDevices();
  if (devices.empty())
    throw Error("OpenCL: no platform or device found (is pocl-opencl-icd installed?)");
  if (device_index < 0 || size_t(device_index) >= devices.size())
    throw Error("OpenCL: no device " + std::to_string(device_index) + " (" +
                std::to_string(devices.size()) + " found; see 'handsynth devices')");
  cl_device_id dev = devices[size_t(device_index)].device;
  im.device_name = deviceString(dev, CL_DEVICE_NAME);
  im.tess = topo.tess;
  im.vertex_count = topo.vertex_count;

  cl_int err;
  cl_context_properties props[] = {
      CL_CONTEXT_PLATFORM, cl_context_properties(devices[size_t(device_index)].platform), 0};
  im.context = clCreateContext(props, 1, &dev, nullptr, nullptr, &err);
  check(err, "clCreateContext");
  im.queue = clCreateCommandQueue(im.context, dev, 0, &err);
  check(err, "clCreateCommandQueue");

  // Specialize by prepended #defines; the source is byte-identical for the same T, so PoCL's
  // on-disk kernel cache serves the second run without recompiling.
  std::string source = "#define HS_TESS " + std::to_string(topo.tess) + "\n";
  source += kSource_hand_model_h;
  source += kSource_hand_model_cl;
  source += source_suffix;
  const char* text = source.c_str();
  size_t length = source.size();
  im.program = clCreateProgramWithSource(im.context, 1, &text, &length, &err);
  check(err, "clCreateProgramWithSource");
  auto start = std::chrono::steady_clock::now();
  err = clBuildProgram(im.program, 1, &dev, "-cl-std=CL1.2 -cl-fp32-correctly-rounded-divide-sqrt",
                       nullptr, nullptr);
  im.build_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (err != CL_SUCCESS) {
    size_t n = 0;
    clGetProgramBuildInfo(im.program, dev, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n);
    std::string log(n, '\0');
    clGetProgramBuildInfo(im.program, dev, CL_PROGRAM_BUILD_LOG, n, log.data(), nullptr);
    throw Error("OpenCL: program build failed (error " + std::to_string(err) + ") on " +
                im.device_name + ":\n" + log);
  }
  im.k_nets = clCreateKernel(im.program, "hs_control_nets", &err);
  check(err, "clCreateKernel(hs_control_nets)");
  im.k_surfaces = clCreateKernel(im.program, "hs_surfaces", &err);
  check(err, "clCreateKernel(hs_surfaces)");

  // Basis tables: built once per run on the host (topology), read-only on the device.
  size_t table_bytes = topo.basis.size() * sizeof(float);
  im.basis.m = clCreateBuffer(im.context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, table_bytes,
                              const_cast<float*>(topo.basis.data()), &err);
  check(err, "clCreateBuffer(basis)");
  im.dbasis.m = clCreateBuffer(im.context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, table_bytes,
                               const_cast<float*>(topo.dbasis.data()), &err);
  check(err, "clCreateBuffer(dbasis)");
}

ClBackend::~ClBackend() = default;

const std::string& ClBackend::deviceName() const {
  return impl_->device_name;
}
double ClBackend::buildSeconds() const {
  return impl_->build_seconds;
}

void ClBackend::controlNets(float* ctrl, float* joints, const HsRig& rig, const float* dofs,
                            size_t count) {
  if (count == 0) return;
  Impl& im = *impl_;
  cl_int err;
  if (!im.rig.m || std::memcmp(&im.rig_host, &rig, sizeof(HsRig)) != 0) {
    Mem fresh;
    fresh.m = clCreateBuffer(im.context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof(HsRig),
                             const_cast<HsRig*>(&rig), &err);
    check(err, "clCreateBuffer(rig)");
    std::swap(im.rig.m, fresh.m);
    im.rig_host = rig;
  }
  std::vector<float> joint_scratch;
  if (!joints) {
    joint_scratch.resize(count * kJointFloatsPerPose);
    joints = joint_scratch.data();
  }
  const size_t dof_bytes = count * HS_NUM_DOFS * sizeof(float);
  const size_t ctrl_bytes = count * kCtrlFloatsPerPose * sizeof(float);
  const size_t joint_bytes = count * kJointFloatsPerPose * sizeof(float);
  Mem dof_mem = im.wrap(const_cast<float*>(dofs), dof_bytes, CL_MEM_READ_ONLY);
  Mem ctrl_mem = im.wrap(ctrl, ctrl_bytes, CL_MEM_WRITE_ONLY);
  Mem joint_mem = im.wrap(joints, joint_bytes, CL_MEM_WRITE_ONLY);
  cl_int n = cl_int(count);
  check(clSetKernelArg(im.k_nets, 0, sizeof(cl_mem), &im.rig.m), "clSetKernelArg");
  check(clSetKernelArg(im.k_nets, 1, sizeof(cl_mem), &dof_mem.m), "clSetKernelArg");
  check(clSetKernelArg(im.k_nets, 2, sizeof(cl_mem), &ctrl_mem.m), "clSetKernelArg");
  check(clSetKernelArg(im.k_nets, 3, sizeof(cl_mem), &joint_mem.m), "clSetKernelArg");
  check(clSetKernelArg(im.k_nets, 4, sizeof(cl_int), &n), "clSetKernelArg");
  // A fixed work-group size (global size padded, the kernel ignores the tail) so PoCL builds
  // one work-group function per run whatever the batch size, and its disk cache stays warm.
  size_t local = kNetsGroup, global = (count + local - 1) / local * local;
  check(
      clEnqueueNDRangeKernel(im.queue, im.k_nets, 1, nullptr, &global, &local, 0, nullptr, nullptr),
      "clEnqueueNDRangeKernel(hs_control_nets)");
  im.syncToHost(ctrl_mem, ctrl_bytes);
  im.syncToHost(joint_mem, joint_bytes);
  check(clFinish(im.queue), "clFinish");
}

void ClBackend::surfaces(float* positions, float* normals, const float* ctrl, size_t count) {
  if (count == 0) return;
  Impl& im = *impl_;
  const size_t ctrl_bytes = count * kCtrlFloatsPerPose * sizeof(float);
  const size_t out_bytes = count * im.vertex_count * 3 * sizeof(float);
  Mem ctrl_mem = im.wrap(const_cast<float*>(ctrl), ctrl_bytes, CL_MEM_READ_ONLY);
  Mem pos_mem = im.wrap(positions, out_bytes, CL_MEM_WRITE_ONLY);
  Mem nrm_mem = im.wrap(normals, out_bytes, CL_MEM_WRITE_ONLY);
  cl_int n = cl_int(count);
  check(clSetKernelArg(im.k_surfaces, 0, sizeof(cl_mem), &ctrl_mem.m), "clSetKernelArg");
  check(clSetKernelArg(im.k_surfaces, 1, sizeof(cl_mem), &im.basis.m), "clSetKernelArg");
  check(clSetKernelArg(im.k_surfaces, 2, sizeof(cl_mem), &im.dbasis.m), "clSetKernelArg");
  check(clSetKernelArg(im.k_surfaces, 3, sizeof(cl_mem), &pos_mem.m), "clSetKernelArg");
  check(clSetKernelArg(im.k_surfaces, 4, sizeof(cl_mem), &nrm_mem.m), "clSetKernelArg");
  check(clSetKernelArg(im.k_surfaces, 5, sizeof(cl_int), &n), "clSetKernelArg");
  size_t local = kSurfacesGroup;
  size_t global = (count * HS_NUM_PATCHES * size_t(im.tess + 1) + local - 1) / local * local;
  check(clEnqueueNDRangeKernel(im.queue, im.k_surfaces, 1, nullptr, &global, &local, 0, nullptr,
                               nullptr),
        "clEnqueueNDRangeKernel(hs_surfaces)");
  im.syncToHost(pos_mem, out_bytes);
  im.syncToHost(nrm_mem, out_bytes);
  check(clFinish(im.queue), "clFinish");
}

} // namespace hs
