// handsynth: the streaming pipeline: a oneTBB parallel_pipeline with a few chunks in flight:
//   read (serial, in order: PoseSource) -> evaluate (serial stage, parallel inside: Evaluator)
//   -> rasterize the views a sink wants and write every per-pose output (parallel over poses
//   and chunks: OutputSink::writePose) -> append per chunk in pose order (serial:
//   OutputSink::appendChunk) and progress.
// Knows no file format. Memory is bounded by the chunk size, image size and views.
#pragma once

#include "host/eval/evaluator.h"
#include "host/job/progress.h"
#include "host/job/two_hands.h"
#include "host/poses/pose_source.h"
#include "host/render/arm.h"
#include "host/render/background.h"
#include "host/render/camera_provider.h"
#include "host/render/penetration.h"
#include "host/render/scene_object.h"
#include "host/sensor/sensor.h"
#include "host/sinks/output_sink.h"

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace hs {

// The tessellation of every penetration measure (host/render/penetration.h), whatever the
// run's own: the measure is of one mesh, so a run at T = 16 and one at T = 8 give the same
// depths (the finer mesh's: the coarse one's vertices lie up to ~0.5 mm off it).
constexpr int kPenetrationTess = 16;

// The penetration model of `profile`'s hand at kPenetrationTess: its own topology (the
// profile's palm rule and forearm) and the parts' closing loops, found once from the rest pose.
struct HandPenetrationModel {
  SharedTopology topo;
  PenetrationModel model;
};
std::shared_ptr<const HandPenetrationModel> handPenetrationModel(const HandProfile& profile);

// The penetration of one right hand: its mesh on `run_topo` (`right_positions`) is measured
// when the run's tessellation is kPenetrationTess, else the pose (file units) is evaluated
// again on the model's topology with `rig` (the serial evaluator: the same bits for every
// back end).
Penetration measureHandPenetration(const HandPenetrationModel& model, const HsRig& rig,
                                   const float* pose_file_units, const Topology& run_topo,
                                   const float* right_positions);

struct PipelineInput {
  HandSide hand = HandSide::kRight;
  uint64_t side_seed = 0; // the sampler's seed, else 0
  PoseSource* source;
  PoseBatch first_chunk; // already read from `source` (checked before anything was written)
  Evaluator* evaluator;
  const HandProfile* profile;     // its rig, or a shaped one per pose (PoseBatch::shapes)
  const CameraProvider* cameras;  // may be null when no sink wants views
  std::vector<OutputSink*> sinks; // in order; begin() already called
  std::string out_dir;            // the sinks' output directory (for the summary's byte count)
  size_t chunk = 64;              // poses per chunk
  Progress* progress = nullptr;
  bool stop_on_signal = true; // stop reading when interruptSignal() (host/job/interrupt.h)
  // The hand's penetration model when a sink wantsPenetration(); made from `profile` when null
  // (a caller running many calls keeps one: handPenetrationModel).
  std::shared_ptr<const HandPenetrationModel> penetration;
  // The depth sensor applied to every rasterized view (host/sensor/sensor.h), or null (ideal:
  // no sensor depth); its noise from (sensor_seed, pose index, view).
  const SensorModel* sensor = nullptr;
  uint64_t sensor_seed = 0;
  // A background surface drawn into every view (host/render/background.h), placed from
  // (background_seed, pose index, view).
  BackgroundSpec background;
  uint64_t background_seed = 0;
  // The long arm of every view (host/render/arm.h; built on the evaluator's topology), or null:
  // the views see the hand's mesh as it is.
  const ArmModel* arm = nullptr;
  // An object in every pose's scene (host/render/scene_object.h), placed from (object_seed, pose
  // index) against the hand's mesh at kPenetrationTess; kNone: the hand alone.
  ObjectKind object = ObjectKind::kNone;
  uint64_t object_seed = 0;
  // With an object: close each pose's fingers onto it (host/job/grasp.h); the poses the sinks
  // see are the closed ones.
  bool grasp = false;
  // A second hand in every pose's scene (host/job/two_hands.h), or null: the pose's hand alone.
  const SecondHands* second_hands = nullptr;
};

struct PipelineStats {
  size_t poses = 0, files = 0;
  unsigned long long bytes = 0;
  // Wall time summed per stage (they overlap, so shares are of the summed total).
  double read_s = 0, compute_s = 0, write_s = 0, record_s = 0;
  // Set when reading stopped on a bad row: every chunk before it went through.
  std::string input_error;
  // Set (the signal) when reading stopped on a signal: every chunk read went through.
  int interrupted = 0;
};

// Runs every pose of the source through the stages. A failed write (an hs::Error from a sink)
// cancels the pipeline and propagates: chunks already appended stay listed; a chunk whose files
// were written but not yet appended is not listed (its files exist, unlisted), so the manifest
// is always a correct subset. A bad input row does not throw but is returned in input_error,
// after every chunk before it went through. Sinks' finish() is the caller's.
PipelineStats runPipeline(PipelineInput& input);

} // namespace hs
