// handsynth: the `generate` job: pose file -> control nets -> surfaces -> mesh files + manifest.
#pragma once

#include "host/pose_io.h"
#include "host/profile.h"
#include "host/topology.h"

#include <cstdio>
#include <string>

namespace hs {

enum class MeshFormat { kPly, kObj, kNpy, kNone };
enum class BackendChoice { kAuto, kOpenCl, kTbb };

// Parses "auto" | "opencl" | "tbb"; throws hs::Error otherwise.
BackendChoice parseBackend(const std::string& name);

// Parses "ply" | "obj" | "npy" | "none"; throws hs::Error otherwise.
MeshFormat parseMeshFormat(const std::string& name);

struct GenerateOptions {
  std::string poses_path;
  std::string out_dir;
  std::string profile = "default";
  int tess = kDefaultTess;
  MeshFormat mesh = MeshFormat::kPly;
  int threads = 0; // 0: all cores
  bool clamp = false;
  bool controlnets = false;
  size_t chunk = 256; // poses computed together before their files are written
  BackendChoice backend = BackendChoice::kAuto;
  int cl_device = -1; // -1: defaultClDevice()
};

struct GenerateReport {
  size_t poses = 0, files = 0, clamped = 0;
  std::string backend; // "opencl (<device>)" or "tbb"
};

// Runs the job. All input is read and validated before the first file is written; every file is
// written under a temporary name and renamed into place; the manifest comes last. Throws
// hs::Error (bad input, unwritable output) with a message naming the file, row and column.
GenerateReport runGenerate(const GenerateOptions& options, std::FILE* log);

// controlnets/<index>.json for one pose (see README: "Control-net JSON").
std::string controlNetJson(const Topology& topo, const HsRig& rig, const float* dofs_kernel,
                           const float* ctrl);

} // namespace hs
