// handsynth: the library front end for callers that want arrays, not files (the Python module,
// python/): meshes and rendered views of poses given in memory, through the same pipeline,
// evaluators and annotations as `generate` (host/job/pipeline.h), so the numbers are the ones
// the files hold, bit for bit (tests/python/test_module.py checks it).
#pragma once

#include "host/eval/evaluator_factory.h"
#include "host/job/two_hands.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/render/arm.h"
#include "host/render/background.h"
#include "host/render/camera_provider.h"
#include "host/render/penetration.h"
#include "host/render/scene_object.h"
#include "host/sensor/sensor.h"
#include "host/sinks/array_sink.h"
#include "host/sinks/output_sink.h"

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace hs {

struct HandPenetrationModel; // host/job/pipeline.h

struct SynthesizerOptions {
  std::string profile = "default"; // bundled name or .json path
  int tess = kDefaultTess;
  Backend backend = Backend::kAuto;
  int cl_device = -1;
  HandSide hand = HandSide::kRight; // kBoth: per pose, isLeftHand(kBoth, side_seed, index)
  std::string joint_order = "mediapipe21";
  bool clamp = false; // clamp out-of-limit values (else an error naming row and column)
};

// Poses of one call: count x kNumDofs floats (file units), optional shapes (count x
// kShapeDims) and ids; pose i has global index first_index + i (what `generate` calls the pose
// index: sampled cameras and kBoth's side depend on it).
struct PoseArrays {
  const float* poses = nullptr;
  size_t count = 0;
  const float* shapes = nullptr;
  const std::string* ids = nullptr;
  size_t first_index = 0;
  uint64_t side_seed = 0; // --hand both: the sampler's seed of a sampled run, else 0
};

// One Synthesizer serves one call at a time (calls lock it; the parallelism is inside a call);
// use one per thread to run calls side by side.
class Synthesizer {
public:
  explicit Synthesizer(const SynthesizerOptions& options);
  ~Synthesizer();

  const HandProfile& profile() const { return *profile_; }
  const Topology& topology() const { return *topo_; }
  const SynthesizerOptions& options() const { return options_; }
  std::string backendName() const;
  const std::string& notice() const { return notice_; } // the auto back end's choice

  // Views per pose for `views` (the camera spec checked; hs::Error naming it otherwise).
  size_t viewCount(const ViewOptions& views) const;
  // Runs the poses through the pipeline into `targets` (its first, count and views must match
  // `poses` and `views`; the other pointers choose what is filled). Throws hs::Error on a bad
  // pose (naming the row and column) or camera spec before anything is filled. Called in a
  // child forked after the OpenCL evaluator was made: an auto back end switches to oneTBB
  // (notice() says so), an explicit "opencl" one throws hs::Error naming the fix; never hangs.
  // `background` is drawn into every view and `sensor` (null or ideal: none) applied to it, both
  // from sensor_seed, as `generate --background --sensor --sensor-seed` do; `arm` is the views'
  // arm, as `generate --arm` (auto: long with sampled cameras); `object` is put into every
  // pose's scene from sensor_seed, as `generate --object` (host/render/scene_object.h), and with
  // `grasp` the fingers closed onto it, as `generate --grasp` (host/job/grasp.h); `hands` 2 puts
  // a second hand beside each pose's, from sensor_seed, as `generate --hands 2`
  // (host/job/two_hands.h; targets.hands must be 2).
  void run(const PoseArrays& poses, const ViewOptions* views, ArrayTargets targets,
           const SensorModel* sensor = nullptr, uint64_t sensor_seed = 0,
           const BackgroundSpec& background = BackgroundSpec(), ArmKind arm = ArmKind::kAuto,
           ObjectKind object = ObjectKind::kNone, bool grasp = false, int hands = 1);

private:
  SynthesizerOptions options_;
  std::shared_ptr<const HandProfile> profile_;
  SharedTopology topo_; // shared with the evaluator and each call's run context
  std::shared_ptr<const HandPenetrationModel> penetration_; // made at the first call that asks
  std::shared_ptr<const ArmModel> arm_;                     // made at the first long-arm call
  std::shared_ptr<const SecondHands> second_hands_;         // the last two-hand call's (its seed)
  uint64_t second_hands_seed_ = 0;
  std::unique_ptr<Evaluator> evaluator_;
  std::string notice_;
  bool opencl_ = false; // evaluator_ is the OpenCL one
  std::mutex mutex_;
};

} // namespace hs
