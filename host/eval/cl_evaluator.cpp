#include "host/eval/cl_evaluator.h"

#include "host/eval/cl_fork.h"
#include "host/eval/cl_handle.h"
#include "host/util/error.h"

#include "kernel_sources.h"

#include <CL/cl.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <utility>

namespace hs {

namespace {

// In a child that inherited the runtime through fork (host/eval/cl_fork.h).
void refuseIfInherited() {
  if (openClInheritedThroughFork()) throw Error(kClForkMessage);
}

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
  if (openClInheritedThroughFork()) return out;
  noteOpenClStarting();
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

namespace {

// Declared after the buffers that wrap caller memory, so it runs before they are released: on
// an error after a launch, wait for the device before the caller's arrays can go away.
struct FinishOnUnwind {
  cl_command_queue queue;
  int uncaught = std::uncaught_exceptions();
  ~FinishOnUnwind() {
    if (std::uncaught_exceptions() > uncaught) clFinish(queue);
  }
};

class ClEvaluatorImpl final : public ClEvaluator {
public:
  ClEvaluatorImpl(int device_index, SharedTopology shared, const std::string& source_suffix);

  void controlNets(float* ctrl, float* joints, RigSpan rigs, const float* dofs,
                   size_t count) override;
  void surfaces(float* positions, float* normals, const float* ctrl, size_t count) override;
  std::string name() const override { return "opencl (" + device_name_ + ")"; }
  const std::string& deviceName() const override { return device_name_; }
  double buildSeconds() const override { return build_seconds_; }

private:
  // A buffer over caller memory: PoCL's CPU device uses the host pointer in place (no copy).
  ClMem wrap(void* host, size_t bytes, cl_mem_flags access) {
    cl_int err;
    ClMem mem(clCreateBuffer(context_.get(), access | CL_MEM_USE_HOST_PTR, bytes, host, &err));
    check(err, "clCreateBuffer");
    return mem;
  }

  // Map + unmap makes the device's writes visible in the host pointer (a no-op copy on PoCL).
  void syncToHost(const ClMem& mem, size_t bytes) {
    cl_int err;
    void* p = clEnqueueMapBuffer(queue_.get(), mem.get(), CL_TRUE, CL_MAP_READ, 0, bytes, 0,
                                 nullptr, nullptr, &err);
    check(err, "clEnqueueMapBuffer");
    check(clEnqueueUnmapMemObject(queue_.get(), mem.get(), p, 0, nullptr, nullptr),
          "clEnqueueUnmapMemObject");
  }

  void setArg(const ClKernel& kernel, cl_uint index, const ClMem& mem) {
    check(clSetKernelArg(kernel.get(), index, sizeof(cl_mem), mem.address()), "clSetKernelArg");
  }

  // Launches `kernel` over `items` work-items (the count as its last argument, `count_arg`) with
  // a fixed work-group size and the global size padded (the kernels ignore the tail), so PoCL
  // builds one work-group function per run whatever the batch size and its disk cache stays
  // warm.
  void launch(const ClKernel& kernel, cl_uint count_arg, size_t count, size_t items, size_t local,
              const char* name) {
    cl_int n = cl_int(count);
    check(clSetKernelArg(kernel.get(), count_arg, sizeof(cl_int), &n), "clSetKernelArg");
    size_t global = (items + local - 1) / local * local;
    check(clEnqueueNDRangeKernel(queue_.get(), kernel.get(), 1, nullptr, &global, &local, 0,
                                 nullptr, nullptr),
          name);
  }

  // Members release in reverse order: buffers and kernels before the program, queue, context.
  ClContext context_;
  ClQueue queue_;
  ClProgram program_;
  ClKernel k_nets_, k_surfaces_;
  ClMem basis_, dbasis_;
  // One rig for every pose is per run: uploaded once and again only if a caller passes a
  // different one (rigs per pose are wrapped per call).
  ClMem rig_, slots_;
  HsRig rig_host_{};
  std::string device_name_;
  double build_seconds_ = 0;
};

ClEvaluatorImpl::ClEvaluatorImpl(int device_index, SharedTopology shared,
                                 const std::string& source_suffix)
    : ClEvaluator(std::move(shared)) {
  refuseIfInherited();
  const Topology& topo = topology();
  std::vector<FlatDevice> devices = allDevices();
  if (devices.empty())
    throw Error("OpenCL: no platform or device found (is pocl-opencl-icd installed?)");
  if (device_index < 0 || size_t(device_index) >= devices.size())
    throw Error("OpenCL: no device " + std::to_string(device_index) + " (" +
                std::to_string(devices.size()) + " found; see 'handsynth devices')");
  cl_device_id dev = devices[size_t(device_index)].device;
  device_name_ = deviceString(dev, CL_DEVICE_NAME);

  cl_int err;
  cl_context_properties props[] = {
      CL_CONTEXT_PLATFORM, cl_context_properties(devices[size_t(device_index)].platform), 0};
  context_.reset(clCreateContext(props, 1, &dev, nullptr, nullptr, &err));
  check(err, "clCreateContext");
  queue_.reset(clCreateCommandQueue(context_.get(), dev, 0, &err));
  check(err, "clCreateCommandQueue");

  // Specialize by prepended #defines; the source is byte-identical for the same T, so PoCL's
  // on-disk kernel cache serves the second run without recompiling.
  std::string source = "#define HS_TESS " + std::to_string(topo.tess) + "\n";
  source += "#define HS_EVAL_PATCHES " + std::to_string(topo.patches.size()) + "\n";
  for (const char* part : kKernelSources) source += part; // the modules, then hand_model.cl
  source += source_suffix;
  const char* text = source.c_str();
  size_t length = source.size();
  program_.reset(clCreateProgramWithSource(context_.get(), 1, &text, &length, &err));
  check(err, "clCreateProgramWithSource");
  auto start = std::chrono::steady_clock::now();
  err = clBuildProgram(program_.get(), 1, &dev,
                       "-cl-std=CL1.2 -cl-fp32-correctly-rounded-divide-sqrt", nullptr, nullptr);
  build_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (err != CL_SUCCESS) {
    size_t n = 0;
    clGetProgramBuildInfo(program_.get(), dev, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n);
    std::string log(n, '\0');
    clGetProgramBuildInfo(program_.get(), dev, CL_PROGRAM_BUILD_LOG, n, log.data(), nullptr);
    throw Error("OpenCL: program build failed (error " + std::to_string(err) + ") on " +
                device_name_ + ":\n" + log);
  }
  k_nets_.reset(clCreateKernel(program_.get(), "hs_control_nets", &err));
  check(err, "clCreateKernel(hs_control_nets)");
  k_surfaces_.reset(clCreateKernel(program_.get(), "hs_surfaces", &err));
  check(err, "clCreateKernel(hs_surfaces)");

  // Basis tables: built once per run on the host (topology), read-only on the device.
  size_t table_bytes = topo.basis.size() * sizeof(float);
  basis_.reset(clCreateBuffer(context_.get(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, table_bytes,
                              const_cast<float*>(topo.basis.data()), &err));
  check(err, "clCreateBuffer(basis)");
  dbasis_.reset(clCreateBuffer(context_.get(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, table_bytes,
                               const_cast<float*>(topo.dbasis.data()), &err));
  check(err, "clCreateBuffer(dbasis)");
  // Which control-net slot each evaluated patch reads (Topology::patches[k].slot).
  std::vector<cl_int> slots;
  for (const PatchInfo& info : topo.patches) slots.push_back(cl_int(info.slot));
  slots_.reset(clCreateBuffer(context_.get(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                              slots.size() * sizeof(cl_int), slots.data(), &err));
  check(err, "clCreateBuffer(slots)");
}

void ClEvaluatorImpl::controlNets(float* ctrl, float* joints, RigSpan rigs, const float* dofs,
                                  size_t count) {
  refuseIfInherited(); // an evaluator made before the fork: its queue's threads are gone
  if (count == 0) return;
  if (rigs.stride > 1) throw std::logic_error("controlNets: rig stride must be 0 or 1");
  cl_int err;
  ClMem per_pose_rigs;
  if (rigs.stride == 0 && (!rig_ || std::memcmp(&rig_host_, rigs.first, sizeof(HsRig)) != 0)) {
    rig_.reset(clCreateBuffer(context_.get(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                              sizeof(HsRig), const_cast<HsRig*>(rigs.first), &err));
    check(err, "clCreateBuffer(rig)");
    rig_host_ = *rigs.first;
  }
  if (rigs.stride == 1)
    per_pose_rigs = wrap(const_cast<HsRig*>(rigs.first), count * sizeof(HsRig), CL_MEM_READ_ONLY);
  const cl_int rig_stride = cl_int(rigs.stride);
  std::vector<float> joint_scratch;
  if (!joints) {
    joint_scratch.resize(count * kJointFloatsPerPose);
    joints = joint_scratch.data();
  }
  const size_t dof_bytes = count * kDofFloatsPerPose * sizeof(float);
  const size_t ctrl_bytes = count * kCtrlFloatsPerPose * sizeof(float);
  const size_t joint_bytes = count * kJointFloatsPerPose * sizeof(float);
  ClMem dof_mem = wrap(const_cast<float*>(dofs), dof_bytes, CL_MEM_READ_ONLY);
  ClMem ctrl_mem = wrap(ctrl, ctrl_bytes, CL_MEM_WRITE_ONLY);
  ClMem joint_mem = wrap(joints, joint_bytes, CL_MEM_WRITE_ONLY);
  FinishOnUnwind finish_on_error{queue_.get()};
  setArg(k_nets_, 0, rigs.stride == 1 ? per_pose_rigs : rig_);
  check(clSetKernelArg(k_nets_.get(), 1, sizeof(cl_int), &rig_stride), "clSetKernelArg");
  setArg(k_nets_, 2, dof_mem);
  setArg(k_nets_, 3, ctrl_mem);
  setArg(k_nets_, 4, joint_mem);
  launch(k_nets_, 5, count, count, kNetsGroup, "clEnqueueNDRangeKernel(hs_control_nets)");
  syncToHost(ctrl_mem, ctrl_bytes);
  syncToHost(joint_mem, joint_bytes);
  check(clFinish(queue_.get()), "clFinish");
}

void ClEvaluatorImpl::surfaces(float* positions, float* normals, const float* ctrl, size_t count) {
  refuseIfInherited();
  if (count == 0) return;
  const Topology& topo = topology();
  const size_t ctrl_bytes = count * kCtrlFloatsPerPose * sizeof(float);
  const size_t out_bytes = count * topo.vertex_count * 3 * sizeof(float);
  ClMem ctrl_mem = wrap(const_cast<float*>(ctrl), ctrl_bytes, CL_MEM_READ_ONLY);
  ClMem pos_mem = wrap(positions, out_bytes, CL_MEM_WRITE_ONLY);
  ClMem nrm_mem = wrap(normals, out_bytes, CL_MEM_WRITE_ONLY);
  FinishOnUnwind finish_on_error{queue_.get()};
  setArg(k_surfaces_, 0, ctrl_mem);
  setArg(k_surfaces_, 1, basis_);
  setArg(k_surfaces_, 2, dbasis_);
  setArg(k_surfaces_, 3, pos_mem);
  setArg(k_surfaces_, 4, nrm_mem);
  setArg(k_surfaces_, 5, slots_);
  launch(k_surfaces_, 6, count, count * topo.patches.size() * size_t(topo.grid), kSurfacesGroup,
         "clEnqueueNDRangeKernel(hs_surfaces)");
  syncToHost(pos_mem, out_bytes);
  syncToHost(nrm_mem, out_bytes);
  check(clFinish(queue_.get()), "clFinish");
}

} // namespace

std::unique_ptr<ClEvaluator> makeClEvaluator(int device_index, SharedTopology topo,
                                             const std::string& source_suffix) {
  return std::make_unique<ClEvaluatorImpl>(device_index, std::move(topo), source_suffix);
}

} // namespace hs
