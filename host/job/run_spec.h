// handsynth: the description of a `generate` run: where its poses come from, the hand, the views,
// the outputs and the run directory. validate() checks what the library can check of the
// description alone (the CLI checks its flags first); runRecordJson is its run record
// (run.json; its outputs and dataset.json's conventions come from host/sinks/output_records.h).
#pragma once

#include "host/eval/evaluator_factory.h"
#include "host/job/run_dir.h"
#include "host/model/topology.h"
#include "host/poses/pose_source.h"
#include "host/poses/sampler.h"
#include "host/render/arm.h"
#include "host/render/background.h"
#include "host/render/camera_provider.h"
#include "host/render/scene_object.h"
#include "host/sensor/sensor.h"
#include "host/sinks/output_records.h"
#include "host/sinks/sinks.h"

#include <cstddef>
#include <optional>
#include <string>

namespace hs {

struct RunSpec {
  // The poses: a pose file, or the sampler (then `rows` selects the sample indices first ..
  // first + count - 1 of sample.count, and dataset.json records its settings and totals).
  std::string poses_path; // .csv or .npy, "-" for standard input
  std::optional<SamplerOptions> sample;
  PoseFileOptions rows; // clamping, and the row range (first, count) to read
  // The hand.
  std::string profile = "default";
  HandSide hand = HandSide::kRight;        // left: the right hand mirrored in x; both: per pose
  std::string joint_order = "mediapipe21"; // the written keypoints' order
  int tess = kDefaultTess;                 // kMinTess..kMaxTess
  Backend backend = Backend::kAuto;
  int cl_device = -1; // -1: defaultClDevice()
  // The views (fixed or sampled cameras) and what is written.
  ViewOptions view;
  OutputOptions outputs; // outputs.sensor_depth: set when `sensor` is not ideal
  // The depth sensor of every view (host/sensor/sensor.h; loadSensor) and its noise seed.
  SensorModel sensor;
  uint64_t sensor_seed = 0;
  // A background surface in every view (host/render/background.h), placed from sensor_seed.
  BackgroundSpec background;
  // The arm of the views (host/render/arm.h): auto is long with sampled cameras.
  ArmKind arm = ArmKind::kAuto;
  // An object in every pose's scene (host/render/scene_object.h), placed from sensor_seed.
  ObjectKind object = ObjectKind::kNone;
  bool grasp = false; // close the fingers onto the object (host/job/grasp.h)
  // 2: a second hand, a left one, in every pose's scene (host/job/two_hands.h), from sensor_seed.
  int hands = 1;
  // The run directory: created if missing; this shard's slice of the poses; continue the run
  // it holds after its last complete pose, or replace the run it holds (host/job/run_dir.h).
  std::string out_dir;
  ShardSpec shard;
  bool resume = false, overwrite = false;
  size_t chunk = 64;  // poses per pipeline chunk, >= 1 (outputs do not depend on it)
  bool quiet = false; // no notice, progress or summary on the log

  // Throws hs::Error naming what is wrong.
  void validate() const;
};

// Whether `profile`'s hand has a forearm (the palm sheet's, forearm_length > 0).
bool hasForearm(const HandProfile& profile);
// The arm of `spec`'s views, auto resolved (host/render/arm.h).
ArmKind runArm(const RunSpec& spec, const HandProfile& profile);

// Whether `path` names a regular file (not "-", a pipe or a directory).
bool isRegularFile(const std::string& path);

// The run record (<out>/run<suffix>.json): everything that decides the bytes of the outputs, so
// that --resume can tell the same run from another (host/job/run_dir.h). Not the thread count
// or the chunk size: outputs do not depend on them. Also the run's poses [first, first + n),
// this shard's slice [lo, hi) of them, and the files the sinks write.
std::string runRecordJson(const RunSpec& spec, const HandProfile& profile,
                          const PoseSampler* sampler, const std::string& backend,
                          const std::string& profile_hash, const RunFileList& files, size_t first,
                          size_t n, size_t lo, size_t hi);

} // namespace hs
