#include "host/generate.h"

#include "host/backend_opencl.h"
#include "host/backend_tbb.h"
#include "host/error.h"
#include "host/file_util.h"
#include "host/mesh_io.h"

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <charconv>
#include <cstring>
#include <memory>
#include <vector>

namespace hs {

MeshFormat parseMeshFormat(const std::string& name) {
  if (name == "ply") return MeshFormat::kPly;
  if (name == "obj") return MeshFormat::kObj;
  if (name == "npy") return MeshFormat::kNpy;
  if (name == "none") return MeshFormat::kNone;
  throw Error("--mesh: unknown format '" + name + "' (ply, obj, npy, none)");
}

BackendChoice parseBackend(const std::string& name) {
  if (name == "auto") return BackendChoice::kAuto;
  if (name == "opencl") return BackendChoice::kOpenCl;
  if (name == "tbb") return BackendChoice::kTbb;
  throw Error("--backend: unknown back end '" + name + "' (auto, opencl, tbb)");
}

namespace {

// The one place that picks the back end. auto: OpenCL when a device is found and the program
// builds, else oneTBB, with one line on stderr saying which and why; opencl: failure is an error.
std::unique_ptr<ClBackend> selectBackend(const GenerateOptions& opt, const Topology& topo,
                                         std::FILE* log, std::string* name) {
  *name = "tbb";
  if (opt.backend == BackendChoice::kTbb) return nullptr;
  try {
    auto cl =
        std::make_unique<ClBackend>(opt.cl_device >= 0 ? opt.cl_device : defaultClDevice(), topo);
    *name = "opencl (" + cl->deviceName() + ")";
    if (log && opt.backend == BackendChoice::kAuto)
      std::fprintf(log, "handsynth: back end: OpenCL on %s\n", cl->deviceName().c_str());
    return cl;
  } catch (const Error& e) {
    if (opt.backend == BackendChoice::kOpenCl)
      throw Error(std::string("--backend opencl: ") + e.what());
    std::string why = e.what();
    if (size_t nl = why.find('\n'); nl != std::string::npos) why = why.substr(0, nl) + " ...";
    if (log)
      std::fprintf(log, "handsynth: back end: oneTBB (OpenCL unavailable: %s)\n", why.c_str());
    return nullptr;
  }
}

// Shortest decimal that reads back to the same float.
void appendFloat(std::string& out, float v) {
  char buf[32];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

void appendVec(std::string& out, const float* v, int n) {
  out += '[';
  for (int i = 0; i < n; ++i) {
    if (i) out += ',';
    appendFloat(out, v[i]);
  }
  out += ']';
}

void appendVec(std::string& out, HsVec3 v) {
  float f[3] = {v.x, v.y, v.z};
  appendVec(out, f, 3);
}

void appendJsonString(std::string& out, const std::string& s) {
  out += '"';
  for (char ch : s) {
    unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  out += '"';
}

std::string indexName(size_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06zu", index);
  return buf;
}

} // namespace

std::string controlNetJson(const Topology& topo, const HsRig& rig, const float* dofs_kernel,
                           const float* ctrl) {
  HsSkeleton sk;
  hs_skeleton(&rig, dofs_kernel, &sk);
  std::string out;
  out.reserve(64 * 1024);
  out += "{\"joints\":[";
  for (int j = 0; j < HS_NUM_JOINTS; ++j) {
    if (j) out += ',';
    appendVec(out, sk.joint[j]);
  }
  out += "],\"patches\":[";
  for (size_t p = 0; p < topo.patches.size(); ++p) {
    const PatchInfo& info = topo.patches[p];
    const HsBone& bone = sk.bone[info.bone_index];
    if (p) out += ',';
    out += "\n{\"bone\":";
    appendJsonString(out, info.bone);
    out += ",\"side\":\"";
    out += info.side;
    out += "\",\"from\":" + std::to_string(info.from) + ",\"to\":" + std::to_string(info.to);
    out += ",\"frame\":{\"d\":";
    appendVec(out, bone.d);
    out += ",\"e\":";
    appendVec(out, bone.e);
    out += ",\"n\":";
    appendVec(out, bone.n);
    out += "},\"points\":[";
    for (int i = 0; i < 4; ++i) {
      if (i) out += ',';
      out += '[';
      for (int j = 0; j < 4; ++j) {
        if (j) out += ',';
        appendVec(out, ctrl + (p * HS_CTRL_PER_PATCH + size_t(i) * 4 + size_t(j)) * 4, 4);
      }
      out += ']';
    }
    out += "]}";
  }
  out += "\n]}\n";
  return out;
}

GenerateReport runGenerate(const GenerateOptions& opt, std::FILE* log) {
  if (opt.tess < kMinTess || opt.tess > kMaxTess)
    throw Error("--tess: " + std::to_string(opt.tess) + " outside " + std::to_string(kMinTess) +
                ".." + std::to_string(kMaxTess));
  std::unique_ptr<tbb::global_control> cap;
  if (opt.threads > 0)
    cap = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                size_t(opt.threads));

  // Read and validate everything before writing anything.
  HandProfile prof = loadProfile(opt.profile);
  PoseBatch batch = readPoses(opt.poses_path, prof);
  GenerateReport report;
  report.poses = batch.count;
  report.clamped = applyLimits(batch, prof, opt.clamp, opt.poses_path);
  if (opt.clamp && log) std::fprintf(log, "handsynth: clamped %zu values\n", report.clamped);

  const Topology topo = buildTopology(opt.tess);
  std::unique_ptr<ClBackend> cl = selectBackend(opt, topo, log, &report.backend);
  makeDirectories(opt.out_dir);
  const std::string mesh_dir = opt.out_dir + "/meshes", ctrl_dir = opt.out_dir + "/controlnets";
  if (opt.mesh == MeshFormat::kPly || opt.mesh == MeshFormat::kObj) makeDirectories(mesh_dir);
  if (opt.controlnets) makeDirectories(ctrl_dir);

  // Batched NPY: headers now, rows streamed chunk by chunk, renamed into place at the end.
  std::unique_ptr<AtomicFile> npy_pos, npy_nrm;
  if (opt.mesh == MeshFormat::kNpy) {
    std::vector<size_t> shape = {batch.count, topo.vertex_count, 3};
    npy_pos = std::make_unique<AtomicFile>(opt.out_dir + "/vertices.npy");
    npy_nrm = std::make_unique<AtomicFile>(opt.out_dir + "/normals.npy");
    npy_pos->write(npyHeader(NpyType::kFloat32, shape));
    npy_nrm->write(npyHeader(NpyType::kFloat32, shape));
  }

  const char* ext = opt.mesh == MeshFormat::kObj ? ".obj" : ".ply";
  const size_t chunk = std::max<size_t>(1, opt.chunk);
  std::vector<float> dofs(chunk * HS_NUM_DOFS), ctrl(chunk * kCtrlFloatsPerPose);
  std::vector<float> positions(chunk * topo.vertex_count * 3), normals(positions.size());
  std::string manifest;
  for (size_t first = 0; first < batch.count; first += chunk) {
    const size_t n = std::min(chunk, batch.count - first);
    for (size_t i = 0; i < n; ++i) poseToKernelUnits(&dofs[i * HS_NUM_DOFS], batch.pose(first + i));
    if (cl) {
      cl->controlNets(ctrl.data(), nullptr, prof.rig, dofs.data(), n);
      cl->surfaces(positions.data(), normals.data(), ctrl.data(), n);
    } else {
      controlNetsTbb(ctrl.data(), nullptr, prof.rig, dofs.data(), n);
      surfacesTbb(positions.data(), normals.data(), topo, ctrl.data(), n);
    }

    // Per-pose files in parallel; each is complete or absent.
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
      const std::string name = indexName(first + i);
      const float* pos = &positions[i * topo.vertex_count * 3];
      const float* nrm = &normals[i * topo.vertex_count * 3];
      MeshView view{pos,
                    nrm,
                    topo.part_ids.data(),
                    topo.vertex_count,
                    topo.indices.data(),
                    topo.triangle_count};
      if (opt.mesh == MeshFormat::kPly) writePly(mesh_dir + "/" + name + ".ply", view);
      if (opt.mesh == MeshFormat::kObj) writeObj(mesh_dir + "/" + name + ".obj", view);
      if (opt.controlnets)
        writeFileAtomic(
            ctrl_dir + "/" + name + ".json",
            controlNetJson(topo, prof.rig, &dofs[i * HS_NUM_DOFS], &ctrl[i * kCtrlFloatsPerPose]));
    });
    if (npy_pos) {
      npy_pos->write(positions.data(), n * topo.vertex_count * 3 * sizeof(float));
      npy_nrm->write(normals.data(), n * topo.vertex_count * 3 * sizeof(float));
    }

    // Manifest records in pose order.
    for (size_t i = 0; i < n; ++i) {
      const size_t index = first + i;
      const std::string name = indexName(index);
      manifest += "{\"index\":" + std::to_string(index) + ",\"id\":";
      appendJsonString(manifest, batch.ids[index].empty() ? name : batch.ids[index]);
      manifest += ",\"dofs\":{";
      for (int d = 0; d < HS_NUM_DOFS; ++d) {
        if (d) manifest += ',';
        manifest += '"';
        manifest += dofTable()[d].name;
        manifest += "\":";
        appendFloat(manifest, batch.pose(index)[d]);
      }
      manifest += "},\"files\":{";
      bool any = false;
      auto file = [&](const char* key, const std::string& value) {
        if (any) manifest += ',';
        any = true;
        manifest += '"';
        manifest += key;
        manifest += "\":";
        appendJsonString(manifest, value);
      };
      if (opt.mesh == MeshFormat::kPly || opt.mesh == MeshFormat::kObj)
        file("mesh", "meshes/" + name + ext);
      if (opt.mesh == MeshFormat::kNpy) {
        file("vertices", "vertices.npy");
        file("normals", "normals.npy");
        file("faces", "faces.npy");
      }
      if (opt.controlnets) file("controlnet", "controlnets/" + name + ".json");
      manifest += '}';
      if (opt.mesh == MeshFormat::kNpy) manifest += ",\"npy_row\":" + std::to_string(index);
      manifest += "}\n";
    }
    report.files += n * ((opt.mesh == MeshFormat::kPly || opt.mesh == MeshFormat::kObj) +
                         size_t(opt.controlnets));
  }

  if (npy_pos) {
    npy_pos->commit();
    npy_nrm->commit();
    std::vector<int32_t> faces(topo.indices.begin(), topo.indices.end());
    writeNpy(opt.out_dir + "/faces.npy", NpyType::kInt32, {topo.triangle_count, 3}, faces.data());
    std::vector<int32_t> parts(topo.part_ids.begin(), topo.part_ids.end());
    writeNpy(opt.out_dir + "/part_ids.npy", NpyType::kInt32, {topo.vertex_count}, parts.data());
    report.files += 4;
  }
  writeFileAtomic(opt.out_dir + "/manifest.jsonl", manifest);
  report.files += 1;
  return report;
}

} // namespace hs
