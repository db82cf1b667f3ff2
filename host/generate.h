// handsynth: the `generate` job: pose file -> control nets -> surfaces -> meshes, maps, previews,
// annotations, streamed through a oneTBB pipeline in chunks (bounded memory).
#pragma once

#include "host/camera.h"
#include "host/exr_io.h"
#include "host/pose_io.h"
#include "host/profile.h"
#include "host/topology.h"

#include <cstdio>
#include <string>
#include <vector>

namespace hs {

enum class MeshFormat { kPly, kObj, kNpy, kNone };
enum class BackendChoice { kAuto, kOpenCl, kTbb };

// Parses "ply" | "obj" | "npy" | "none"; throws hs::Error otherwise.
MeshFormat parseMeshFormat(const std::string& name);
// Parses "auto" | "opencl" | "tbb"; throws hs::Error otherwise.
BackendChoice parseBackend(const std::string& name);

struct GenerateOptions {
  std::string poses_path;
  std::string out_dir;
  std::string profile = "default";
  int tess = kDefaultTess;
  MeshFormat mesh = MeshFormat::kPly;
  int threads = 0; // 0: all cores
  bool clamp = false;
  bool controlnets = false;
  size_t chunk = 64; // poses per pipeline chunk
  BackendChoice backend = BackendChoice::kAuto;
  int cl_device = -1; // -1: defaultClDevice()

  // Maps (issue: rasterized depth/normal/part to EXR).
  bool maps = true;
  std::string cameras = "back"; // preset, "all", comma list, or camera JSON file
  int width = 256, height = 256;
  ExrCodec exr_codec = kDefaultExrCodec;
  bool float_normals = false;
  bool geometry_image = false;
  bool preview = false;
  size_t contact_sheet_poses = 16; // first poses shown on previews/contact_sheet.png

  bool quiet = false; // no progress, no summary
};

struct GenerateReport {
  size_t poses = 0, files = 0, clamped = 0;
  unsigned long long bytes = 0;
  double seconds = 0;
  std::string backend; // "opencl (<device>)" or "tbb"
  // Wall time summed per stage (they overlap, so shares are of the summed total).
  double read_s = 0, compute_s = 0, write_s = 0, record_s = 0;
};

// Runs the job. The first chunk is read and validated before anything is written; a bad row
// later stops the run after every pose before it is complete and listed in the manifest, and
// then throws. Every file is written under a temporary name and renamed into place. Throws
// hs::Error (bad input, unwritable output) with a message naming the file, row and column.
// `log` receives the back-end notice, the progress and the summary (unless quiet).
GenerateReport runGenerate(const GenerateOptions& options, std::FILE* log);

// controlnets/<index>.json for one pose (see README: "Control-net JSON").
std::string controlNetJson(const Topology& topo, const HsRig& rig, const float* dofs_kernel,
                           const float* ctrl);

} // namespace hs
