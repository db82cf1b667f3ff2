#include "host/job/synthesizer.h"

#include "host/eval/cl_fork.h"
#include "host/eval/posed_mesh.h"
#include "host/job/assembly.h"
#include "host/job/pipeline.h"
#include "host/job/sample.h"
#include "host/poses/array_pose_source.h"
#include "host/render/camera_provider.h"
#include "host/util/error.h"

namespace hs {

namespace {

// Chunk size of a call (outputs do not depend on it).
constexpr size_t kChunk = 64;

} // namespace

Synthesizer::Synthesizer(const SynthesizerOptions& options)
    : options_(options),
      profile_(std::make_shared<const HandProfile>(loadProfile(options.profile))) {
  checkTess(options.tess);
  jointOrder(options.joint_order); // checked here, not at the first call
  topo_ = buildSharedTopology(options.tess, profile_->rig);
  EvaluatorChoice choice = makeEvaluator(options.backend, topo_, options.cl_device);
  evaluator_ = std::move(choice.evaluator);
  notice_ = choice.notice;
  opencl_ = choice.opencl;
}

Synthesizer::~Synthesizer() = default;

std::string Synthesizer::backendName() const {
  return evaluator_->name();
}

size_t Synthesizer::viewCount(const ViewOptions& views) const {
  return makeCameraProvider(views)->viewsPerPose();
}

void Synthesizer::run(const PoseArrays& poses, const ViewOptions* views, ArrayTargets targets,
                      const SensorModel* sensor, uint64_t sensor_seed,
                      const BackgroundSpec& background, ArmKind arm, ObjectKind object, bool grasp,
                      int hands) {
  if (grasp && object == ObjectKind::kNone)
    throw Error("grasp= closes the fingers onto an object: give object= too");
  if (hands != 1 && hands != 2) throw Error("hands= must be 1 or 2");
  if (hands == 2 && (options_.hand != HandSide::kRight || grasp))
    throw Error("hands=2: the first hand is a right hand (the Synthesizer's hand=\"right\") and "
                "takes no grasp= yet");
  if (targets.hands != hands) throw std::logic_error("synthesizer: targets.hands != hands");
  if (targets.first != poses.first_index || targets.count != poses.count)
    throw std::logic_error("synthesizer: targets do not match the poses");
  std::unique_ptr<CameraProvider> cameras;
  if (views) {
    cameras = makeCameraProvider(*views);
    if (targets.views != cameras->viewsPerPose() || targets.width != views->width ||
        targets.height != views->height)
      throw std::logic_error("synthesizer: targets do not match the views");
  } else if (targets.views != 0) {
    throw std::logic_error("synthesizer: targets want views but none were given");
  }
  targets.order = jointOrder(options_.joint_order);
  std::unique_ptr<PoseSource> source =
      makeArrayPoseSource("poses", *profile_, poses.poses, poses.count, poses.shapes, poses.ids,
                          poses.first_index, options_.clamp);
  if (poses.count == 0) return;
  std::unique_ptr<OutputSink> sink = makeArraySink(targets);
  RunContext run =
      runContext(profile_, topo_, options_.hand, options_.joint_order, poses.first_index);
  run.shapes = poses.shapes != nullptr;
  run.hands = hands;

  std::lock_guard<std::mutex> lock(mutex_);
  if (opencl_ && openClInheritedThroughFork()) {
    // Made before a fork: its PoCL queue would wait forever here (host/eval/cl_fork.h).
    if (options_.backend != Backend::kAuto)
      throw Error(std::string("OpenCL back end requested but unusable: ") + kClForkMessage);
    EvaluatorChoice choice = makeEvaluator(Backend::kAuto, topo_, options_.cl_device);
    evaluator_ = std::move(choice.evaluator); // the old one's handles are leaked, not released
    notice_ = choice.notice;
    opencl_ = false;
  }
  sink->begin(run);
  PoseBatch first_chunk;
  source->next(first_chunk, kChunk);
  PipelineInput input =
      pipelineInput(*profile_, *evaluator_, cameras.get(), {sink.get()}, options_.hand,
                    poses.side_seed, *source, std::move(first_chunk), kChunk);
  input.stop_on_signal = false; // the caller's signals are its own (Python's KeyboardInterrupt)
  if (sensor && !sensor->ideal()) {
    input.sensor = sensor;
    input.sensor_seed = sensor_seed;
  }
  input.background = background;
  input.background_seed = sensor_seed;
  input.object = object;
  input.object_seed = sensor_seed;
  input.grasp = grasp;
  if (hands == 2) {
    if (!second_hands_ || second_hands_seed_ != sensor_seed) {
      second_hands_ = std::make_shared<const SecondHands>(
          *profile_, sensor_seed, makePenetrationCheck(*profile_), kPenetrationTess);
      second_hands_seed_ = sensor_seed;
    }
    input.second_hands = second_hands_.get();
  }
  if (views && resolveArm(arm, views->views > 0, hasForearm(*profile_)) == ArmKind::kLong) {
    if (!arm_) {
      const PosedBatch rest = posedMesh(*profile_, *topo_, profile_->rest.data());
      arm_ = std::make_shared<const ArmModel>(makeArmModel(*topo_, rest.positions.data()));
    }
    input.arm = arm_.get();
  }
  if (sink->wantsPenetration()) {
    if (!penetration_) penetration_ = handPenetrationModel(*profile_);
    input.penetration = penetration_;
  }
  runPipeline(input);
  SinkTotals totals;
  sink->finish(totals);
}

} // namespace hs
