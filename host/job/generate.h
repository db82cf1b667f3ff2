// handsynth: the `generate` job: assembles a pose source, an evaluator, a camera provider and
// the output sinks, checks everything that can be checked before writing, then runs the
// pipeline (host/job/pipeline.h).
#pragma once

#include "host/eval/evaluator_factory.h"
#include "host/job/run_dir.h"
#include "host/model/topology.h"
#include "host/poses/pose_source.h"
#include "host/poses/sampler.h"
#include "host/sinks/sinks.h"

#include <cstdio>
#include <optional>
#include <string>

namespace hs {

struct GenerateOptions {
  std::string poses_path; // .csv or .npy (or `sample` instead)
  // Poses drawn by the sampler instead of read from a file (issue 10; `rows` then selects the
  // sample indices first .. first + count - 1 of sample.count). The run record, with the
  // sampler's settings and totals, is written to <out_dir>/dataset.json.
  std::optional<SamplerOptions> sample;
  PoseFileOptions rows; // clamping, and the row range (first, count) to read
  std::string out_dir;  // created if missing; must not be empty
  std::string profile = "default";
  HandSide hand = HandSide::kRight;        // left: the right hand mirrored in x; both: per pose
  std::string joint_order = "mediapipe21"; // the written keypoints' order
  int tess = kDefaultTess;                 // kMinTess..kMaxTess
  Backend backend = Backend::kAuto;
  int cl_device = -1;           // -1: defaultClDevice()
  std::string cameras = "back"; // preset, "all", comma list, or camera JSON file
  // Sampled cameras instead (views > 0): host/render/sampled_cameras.h.
  size_t views = 0;
  std::string camera_setup = "sphere";
  double fit = 0;
  double min_pixels = 0; // redraw views whose keypoints span fewer pixels
  uint64_t camera_seed = 0;
  int width = 256, height = 256;
  OutputOptions outputs;
  size_t chunk = 64;  // poses per pipeline chunk, >= 1
  bool quiet = false; // no notice, progress or summary on the log
  // Runs that survive (issue 11, host/job/run_dir.h): this shard's slice of the poses; continue
  // the run in out_dir after its last complete pose; or replace the run out_dir holds.
  ShardSpec shard;
  bool resume = false, overwrite = false;
};

struct GenerateReport {
  size_t poses = 0, files = 0, clamped = 0;
  size_t resumed = 0; // poses an earlier run had completed (--resume), not made again
  size_t rejected_draws = 0, unresolved = 0; // sampling: draws over the penetration threshold
  unsigned long long bytes = 0;
  double seconds = 0;
  std::string backend; // the evaluator's name: "opencl (<device>)", "tbb", "serial"
  // Wall time summed per stage (they overlap, so shares are of the summed total).
  double read_s = 0, compute_s = 0, write_s = 0, record_s = 0;
};

// Runs the job. The options, profile, cameras, back end and first chunk of poses are checked
// before anything is written; then the output directory is locked for the run and checked for
// another run's outputs (refused unless resume or overwrite); a bad row later stops the run after
// every chunk before it is complete and listed in the manifest, and then throws. Throws hs::Error
// (bad input, unwritable output) naming the file, row and column. `log` (may be null) receives the
// back-end notice, progress and the clamp count unless quiet.
// A signal (host/job/interrupt.h) stops it after the chunks in flight, with hs::Interrupted.
GenerateReport runGenerate(const GenerateOptions& options, std::FILE* log);

} // namespace hs
