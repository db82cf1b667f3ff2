#include "host/generate.h"

#include "host/backend_opencl.h"
#include "host/backend_tbb.h"
#include "host/error.h"
#include "host/file_util.h"
#include "host/mesh_io.h"
#include "host/pose_stream.h"
#include "host/preview.h"
#include "host/raster.h"

#include <tbb/concurrent_queue.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <unistd.h>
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

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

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

// ---- JSON text (hand-written: the hot path writes many small records) ---------------------

// Shortest decimal that reads back to the same float / double.
void appendFloat(std::string& out, float v) {
  char buf[32];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}
void appendDouble(std::string& out, double v) {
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

void appendKey(std::string& out, const char* key) {
  out += '"';
  out += key;
  out += "\":";
}

void appendCamera(std::string& out, const Camera& cam) {
  out += "{\"name\":";
  appendJsonString(out, cam.name);
  const std::pair<const char*, double> intrinsics[] = {
      {"fx", cam.fx}, {"fy", cam.fy}, {"cx", cam.cx}, {"cy", cam.cy}};
  for (const auto& [key, value] : intrinsics) {
    out += ',';
    appendKey(out, key);
    appendDouble(out, value);
  }
  out += ",\"width\":" + std::to_string(cam.width) + ",\"height\":" + std::to_string(cam.height);
  out += ",\"camera_from_hand\":[";
  for (int i = 0; i < 16; ++i) {
    if (i) out += ',';
    appendDouble(out, cam.camera_from_hand[size_t(i)]);
  }
  out += "]}";
}

std::string indexName(size_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06zu", index);
  return buf;
}

unsigned long long fileBytes(const std::string& path) {
  std::error_code ec;
  auto n = std::filesystem::file_size(path, ec);
  return ec ? 0 : n;
}

// A keypoint counts as visible when it projects inside the image and no surface lies more than
// this far in front of it: joints sit on the bone axis, inside the skin, so the surface over a
// visible joint is up to a finger's half-thickness (about 12 mm) closer to the camera.
constexpr double kKeypointVisibilityMarginMm = 15.0;

// ---- One chunk of the stream ---------------------------------------------------------------

struct Chunk {
  size_t first = 0; // index of the first pose
  PoseBatch poses;
  std::vector<float> dofs, ctrl, joints, positions, normals;
  std::vector<std::string> records; // one manifest line per pose
  std::vector<unsigned long long> bytes;
  std::vector<unsigned> files;
  std::vector<Rgb8Image> previews; // only for poses shown on the contact sheet
};

struct ViewScratch {
  RasterMaps maps;
  RasterScratch scratch;
};

// Total data rows of a CSV by counting lines in blocks (for progress and ETA only).
size_t countCsvRows(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return 0;
  std::vector<char> buf(1 << 20);
  size_t lines = 0, n;
  char last = '\n';
  while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) {
    lines += size_t(std::count(buf.data(), buf.data() + n, '\n'));
    last = buf[n - 1];
  }
  std::fclose(f);
  if (last != '\n') ++lines;
  return lines > 0 ? lines - 1 : 0;
}

class Progress {
public:
  Progress(std::FILE* log, bool quiet, size_t total)
      : log_(quiet ? nullptr : log), total_(total), tty_(log_ && isatty(fileno(log_))),
        start_(Clock::now()), last_(start_) {}

  void update(size_t done, bool final_line) {
    if (!log_) return;
    double t = secondsSince(start_);
    double since = std::chrono::duration<double>(Clock::now() - last_).count();
    if (!final_line && since < (tty_ ? 0.2 : 5.0)) return;
    last_ = Clock::now();
    double rate = t > 0 ? double(done) / t : 0.0;
    if (tty_) {
      int width = 30, filled = total_ ? int(double(width) * double(done) / double(total_)) : 0;
      filled = std::min(filled, width);
      std::string bar(size_t(filled), '#');
      bar.append(size_t(width - filled), '.');
      double eta = rate > 0 && total_ > done ? double(total_ - done) / rate : 0.0;
      std::fprintf(log_, "\r[%s] %zu/%zu poses  %.0f poses/s  ETA %.0fs ", bar.c_str(), done,
                   total_, rate, eta);
      if (final_line) std::fputc('\n', log_);
    } else {
      std::fprintf(log_, "handsynth: %zu/%zu poses, %.0f poses/s\n", done, total_, rate);
    }
    std::fflush(log_);
  }

private:
  std::FILE* log_;
  size_t total_;
  bool tty_;
  Clock::time_point start_, last_;
};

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
  const Clock::time_point start = Clock::now();
  if (opt.tess < kMinTess || opt.tess > kMaxTess)
    throw Error("--tess: " + std::to_string(opt.tess) + " outside " + std::to_string(kMinTess) +
                ".." + std::to_string(kMaxTess));
  std::unique_ptr<tbb::global_control> cap;
  if (opt.threads > 0)
    cap = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                size_t(opt.threads));
  const size_t chunk_size = std::max<size_t>(1, opt.chunk);
  const bool per_pose_mesh = opt.mesh == MeshFormat::kPly || opt.mesh == MeshFormat::kObj;

  // Everything that can be checked before writing: profile, cameras, back end, first chunk.
  HandProfile prof = loadProfile(opt.profile);
  std::vector<Camera> cameras;
  if (opt.maps || opt.preview) cameras = loadCameras(opt.cameras, opt.width, opt.height);
  const Topology topo = buildTopology(opt.tess);
  PoseStream stream(opt.poses_path, prof, opt.clamp);
  GenerateReport report;
  std::unique_ptr<ClBackend> cl =
      selectBackend(opt, topo, opt.quiet ? nullptr : log, &report.backend);

  const size_t kTokens = 3; // chunks in flight: read, compute, write overlap
  std::vector<std::unique_ptr<Chunk>> pool;
  tbb::concurrent_bounded_queue<Chunk*> free_chunks;
  for (size_t t = 0; t < kTokens; ++t) {
    pool.push_back(std::make_unique<Chunk>());
    free_chunks.push(pool.back().get());
  }
  Chunk* first_chunk = nullptr;
  free_chunks.pop(first_chunk);
  stream.next(first_chunk->poses, chunk_size); // a bad first chunk: nothing written yet

  // Output layout.
  const std::string& out = opt.out_dir;
  makeDirectories(out);
  if (per_pose_mesh) makeDirectories(out + "/meshes");
  if (opt.controlnets) makeDirectories(out + "/controlnets");
  if (opt.maps) makeDirectories(out + "/maps");
  if (opt.geometry_image) makeDirectories(out + "/geometry");
  if (opt.preview) makeDirectories(out + "/previews");

  // Streamed outputs: committed at the end, or on error with what is complete.
  AtomicFile manifest(out + "/manifest.jsonl");
  std::unique_ptr<AtomicFile> npy_pos, npy_nrm;
  // Header sized for any count, rewritten in place with the final count.
  const size_t kNpyHeaderBytes = 128;
  auto npyShape = [&](size_t n) { return std::vector<size_t>{n, topo.vertex_count, 3}; };
  if (opt.mesh == MeshFormat::kNpy) {
    npy_pos = std::make_unique<AtomicFile>(out + "/vertices.npy");
    npy_nrm = std::make_unique<AtomicFile>(out + "/normals.npy");
    npy_pos->write(npyHeader(NpyType::kFloat32, npyShape(0), kNpyHeaderBytes));
    npy_nrm->write(npyHeader(NpyType::kFloat32, npyShape(0), kNpyHeaderBytes));
  }
  std::vector<Rgb8Image> sheet;

  size_t total = stream.knownTotal() ? stream.knownTotal() : countCsvRows(opt.poses_path);
  Progress progress(log, opt.quiet, total);
  tbb::enumerable_thread_specific<ViewScratch> view_scratch;
  std::string pending_error;
  bool input_done = false;
  size_t next_index = 0, completed = 0;
  std::atomic<long long> write_ns{0};
  const char* mesh_ext = opt.mesh == MeshFormat::kObj ? ".obj" : ".ply";

  // Stage 3 work for one pose: every per-pose file and its manifest record.
  auto writePose = [&](Chunk& ch, size_t i) {
    const size_t index = ch.first + i;
    const std::string name = indexName(index);
    const float* pos = &ch.positions[i * topo.vertex_count * 3];
    const float* nrm = &ch.normals[i * topo.vertex_count * 3];
    const float* joints = &ch.joints[i * kJointFloatsPerPose];
    unsigned long long bytes = 0;
    unsigned files = 0;
    std::string rec;
    rec.reserve(4096);
    rec += "{\"index\":" + std::to_string(index) + ",\"id\":";
    appendJsonString(rec, ch.poses.ids[i].empty() ? name : ch.poses.ids[i]);
    rec += ",\"dofs\":{";
    for (int d = 0; d < HS_NUM_DOFS; ++d) {
      if (d) rec += ',';
      appendKey(rec, dofTable()[d].name);
      appendFloat(rec, ch.poses.pose(i)[d]);
    }
    rec += "},\"files\":{";
    bool any_file = false;
    auto file = [&](const char* key, const std::string& rel) {
      if (any_file) rec += ',';
      any_file = true;
      appendKey(rec, key);
      appendJsonString(rec, rel);
      bytes += fileBytes(out + "/" + rel);
      ++files;
    };
    auto listOnly = [&](const char* key, const std::string& rel) {
      if (any_file) rec += ',';
      any_file = true;
      appendKey(rec, key);
      appendJsonString(rec, rel);
    };

    MeshView view{pos,
                  nrm,
                  topo.part_ids.data(),
                  topo.vertex_count,
                  topo.indices.data(),
                  topo.triangle_count};
    if (opt.mesh == MeshFormat::kPly) writePly(out + "/meshes/" + name + mesh_ext, view);
    if (opt.mesh == MeshFormat::kObj) writeObj(out + "/meshes/" + name + mesh_ext, view);
    if (per_pose_mesh) file("mesh", "meshes/" + name + mesh_ext);
    if (opt.mesh == MeshFormat::kNpy) {
      listOnly("vertices", "vertices.npy");
      listOnly("normals", "normals.npy");
      listOnly("faces", "faces.npy");
    }
    if (opt.controlnets) {
      writeFileAtomic(out + "/controlnets/" + name + ".json",
                      controlNetJson(topo, prof.rig, &ch.dofs[i * HS_NUM_DOFS],
                                     &ch.ctrl[i * kCtrlFloatsPerPose]));
      file("controlnet", "controlnets/" + name + ".json");
    }
    ExrPoseInfo info{index, ch.poses.ids[i].empty() ? name : ch.poses.ids[i], prof.name, ""};
    if (opt.geometry_image) {
      writeGeometryImageExr(out + "/geometry/" + name + ".exr", topo, pos, nrm, info,
                            opt.exr_codec);
      file("geometry_image", "geometry/" + name + ".exr");
    }

    // Views: rasterize once per camera; maps, preview and keypoint annotations share it.
    std::string views = "[";
    ViewScratch& vs = view_scratch.local();
    for (size_t v = 0; v < cameras.size(); ++v) {
      const Camera& cam = cameras[v];
      const bool want_preview = opt.preview && v == 0;
      if (!opt.maps && !want_preview) continue;
      rasterize(vs.maps, vs.scratch, cam, pos, nrm, topo.vertex_count, topo.indices.data(),
                topo.triangle_count, topo.part_ids.data());
      if (v) views += ',';
      views += "{\"camera\":";
      appendCamera(views, cam);
      if (opt.maps) {
        std::string rel = "maps/" + name + "_" + cam.name + ".exr";
        info.view = cam.name;
        writeMapsExr(out + "/" + rel, vs.maps, cam, info, opt.exr_codec, opt.float_normals);
        bytes += fileBytes(out + "/" + rel);
        ++files;
        views += ",\"file\":";
        appendJsonString(views, rel);
      }
      std::string k_cam = "[", k_2d = "[", visible = "[";
      for (int j = 0; j < HS_NUM_JOINTS; ++j) {
        double p_hand[3] = {joints[j * 3], joints[j * 3 + 1], joints[j * 3 + 2]};
        std::array<double, 3> pc = cam.toCamera(p_hand);
        std::array<double, 2> px =
            pc[2] > 0 ? cam.project(pc) : std::array<double, 2>{std::nan(""), std::nan("")};
        bool vis = false;
        if (pc[2] > 0 && px[0] >= 0 && px[1] >= 0 && px[0] < cam.width && px[1] < cam.height) {
          float z = vs.maps.depth[size_t(int(px[1])) * size_t(cam.width) + size_t(int(px[0]))];
          vis = !(double(z) < pc[2] - kKeypointVisibilityMarginMm);
        }
        const char* sep = j ? "," : "";
        k_cam += sep;
        k_2d += sep;
        visible += sep;
        k_cam += '[';
        for (int c = 0; c < 3; ++c) {
          if (c) k_cam += ',';
          appendDouble(k_cam, pc[size_t(c)]);
        }
        k_cam += ']';
        if (pc[2] > 0) {
          k_2d += '[';
          appendDouble(k_2d, px[0]);
          k_2d += ',';
          appendDouble(k_2d, px[1]);
          k_2d += ']';
        } else {
          k_2d += "null";
        }
        visible += vis ? "true" : "false";
      }
      views += ",\"keypoints_camera\":" + k_cam + "],\"keypoints_2d\":" + k_2d +
               "],\"visible\":" + visible + "]}";
      if (want_preview) {
        Rgb8Image img = previewImage(vs.maps);
        std::string rel = "previews/" + name + ".png";
        writePng(out + "/" + rel, img);
        listOnly("preview", rel);
        bytes += fileBytes(out + "/" + rel);
        ++files;
        if (index < opt.contact_sheet_poses) ch.previews[i] = std::move(img);
      }
    }
    views += ']';
    rec += "},\"keypoints_hand\":[";
    for (int j = 0; j < HS_NUM_JOINTS; ++j) {
      if (j) rec += ',';
      appendVec(rec, joints + j * 3, 3);
    }
    rec += ']';
    if (!cameras.empty() && (opt.maps || opt.preview)) rec += ",\"views\":" + views;
    if (opt.mesh == MeshFormat::kNpy) rec += ",\"npy_row\":" + std::to_string(index);
    rec += "}\n";
    ch.records[i] = std::move(rec);
    ch.bytes[i] = bytes;
    ch.files[i] = files;
  };

  auto finish = [&]() {
    if (npy_pos) {
      std::string header = npyHeader(NpyType::kFloat32, npyShape(completed), kNpyHeaderBytes);
      npy_pos->rewriteAt(0, header.data(), header.size());
      npy_nrm->rewriteAt(0, header.data(), header.size());
      npy_pos->commit();
      npy_nrm->commit();
      std::vector<int32_t> faces(topo.indices.begin(), topo.indices.end());
      writeNpy(out + "/faces.npy", NpyType::kInt32, {topo.triangle_count, 3}, faces.data());
      std::vector<int32_t> parts(topo.part_ids.begin(), topo.part_ids.end());
      writeNpy(out + "/part_ids.npy", NpyType::kInt32, {topo.vertex_count}, parts.data());
      for (const char* f : {"vertices.npy", "normals.npy", "faces.npy", "part_ids.npy"})
        report.bytes += fileBytes(out + "/" + f);
      report.files += 4;
    }
    if (opt.preview && !sheet.empty()) {
      writePng(out + "/previews/contact_sheet.png", contactSheet(sheet, 4));
      report.bytes += fileBytes(out + "/previews/contact_sheet.png");
      report.files += 1;
    }
    manifest.commit();
    report.bytes += fileBytes(out + "/manifest.jsonl");
    report.files += 1;
  };

  double read_s = 0, compute_s = 0, record_s = 0;
  try {
    tbb::parallel_pipeline(
        kTokens,
        tbb::make_filter<
            void, Chunk*>(tbb::filter_mode::serial_in_order, [&](tbb::flow_control& fc) -> Chunk* {
          if (input_done) {
            fc.stop();
            return nullptr;
          }
          Clock::time_point t0 = Clock::now();
          Chunk* ch = first_chunk;
          first_chunk = nullptr;
          if (!ch) {
            free_chunks.pop(ch);
            try {
              stream.next(ch->poses, chunk_size);
            } catch (const Error& e) {
              // Stop reading; every complete chunk before this one still goes through.
              pending_error = e.what();
              ch->poses.count = 0;
            }
          }
          read_s += secondsSince(t0);
          if (ch->poses.count == 0) {
            input_done = true;
            free_chunks.push(ch);
            fc.stop();
            return nullptr;
          }
          ch->first = next_index;
          next_index += ch->poses.count;
          return ch;
        }) & tbb::make_filter<Chunk*, Chunk*>(tbb::filter_mode::serial_in_order, [&](Chunk* ch) {
          Clock::time_point t0 = Clock::now();
          const size_t n = ch->poses.count;
          ch->dofs.resize(n * HS_NUM_DOFS);
          ch->ctrl.resize(n * kCtrlFloatsPerPose);
          ch->joints.resize(n * kJointFloatsPerPose);
          ch->positions.resize(n * topo.vertex_count * 3);
          ch->normals.resize(ch->positions.size());
          for (size_t i = 0; i < n; ++i)
            poseToKernelUnits(&ch->dofs[i * HS_NUM_DOFS], ch->poses.pose(i));
          if (cl) {
            cl->controlNets(ch->ctrl.data(), ch->joints.data(), prof.rig, ch->dofs.data(), n);
            cl->surfaces(ch->positions.data(), ch->normals.data(), ch->ctrl.data(), n);
          } else {
            controlNetsTbb(ch->ctrl.data(), ch->joints.data(), prof.rig, ch->dofs.data(), n);
            surfacesTbb(ch->positions.data(), ch->normals.data(), topo, ch->ctrl.data(), n);
          }
          compute_s += secondsSince(t0);
          return ch;
        }) & tbb::make_filter<Chunk*, Chunk*>(tbb::filter_mode::parallel, [&](Chunk* ch) {
          Clock::time_point t0 = Clock::now();
          const size_t n = ch->poses.count;
          ch->records.assign(n, std::string());
          ch->bytes.assign(n, 0);
          ch->files.assign(n, 0);
          ch->previews.assign(n, Rgb8Image());
          tbb::parallel_for(size_t(0), n, [&](size_t i) { writePose(*ch, i); });
          write_ns +=
              std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
          return ch;
        }) & tbb::make_filter<Chunk*, void>(tbb::filter_mode::serial_in_order, [&](Chunk* ch) {
          Clock::time_point t0 = Clock::now();
          const size_t n = ch->poses.count;
          for (size_t i = 0; i < n; ++i) {
            manifest.write(ch->records[i]);
            report.bytes += ch->bytes[i];
            report.files += ch->files[i];
            if (ch->first + i < opt.contact_sheet_poses && ch->previews[i].width > 0)
              sheet.push_back(std::move(ch->previews[i]));
          }
          if (npy_pos) {
            npy_pos->write(ch->positions.data(), ch->positions.size() * sizeof(float));
            npy_nrm->write(ch->normals.data(), ch->normals.size() * sizeof(float));
          }
          completed += n;
          free_chunks.push(ch);
          record_s += secondsSince(t0);
          progress.update(completed, false);
        }));
  } catch (...) {
    // A failed write (full disk, permissions): keep what is complete listed, then report.
    try {
      finish();
    } catch (...) {
    }
    throw;
  }
  finish();
  progress.update(completed, true);

  report.poses = completed;
  report.clamped = stream.clampedCount();
  report.seconds = secondsSince(start);
  report.read_s = read_s;
  report.compute_s = compute_s;
  report.write_s = double(write_ns.load()) * 1e-9;
  report.record_s = record_s;
  if (opt.clamp && log && !opt.quiet)
    std::fprintf(log, "handsynth: clamped %zu values\n", report.clamped);
  if (!pending_error.empty())
    throw Error(pending_error + " (stopped; the " + std::to_string(completed) +
                " poses before it are complete and listed in " + out + "/manifest.jsonl)");
  return report;
}

} // namespace hs
