#include "host/job/synthesizer.h"

#include "host/eval/cl_fork.h"
#include "host/job/pipeline.h"
#include "host/poses/array_pose_source.h"
#include "host/render/camera_provider.h"
#include "host/render/sampled_cameras.h"
#include "host/util/error.h"

namespace hs {

namespace {

// Chunk size of a call (outputs do not depend on it).
constexpr size_t kChunk = 64;

std::unique_ptr<CameraProvider> makeCameras(const HandProfile& profile, const ViewOptions& v) {
  if (v.views > 0)
    return std::make_unique<SampledCameras>(
        profile,
        CameraSampling{v.setup, v.views, v.camera_seed, v.width, v.height, v.fit, v.min_pixels});
  return std::make_unique<FixedCameras>(loadCameras(v.cameras, v.width, v.height));
}

} // namespace

Synthesizer::Synthesizer(const SynthesizerOptions& options)
    : options_(options), profile_(loadProfile(options.profile)) {
  if (options.tess < kMinTess || options.tess > kMaxTess)
    throw Error("tessellation " + std::to_string(options.tess) + " outside " +
                std::to_string(kMinTess) + ".." + std::to_string(kMaxTess));
  jointOrder(options.joint_order); // checked here, not at the first call
  topo_ = buildTopology(options.tess, profile_.rig);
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
  return makeCameras(profile_, views)->viewsPerPose();
}

void Synthesizer::run(const PoseArrays& poses, const ViewOptions* views, ArrayTargets targets) {
  if (targets.first != poses.first_index || targets.count != poses.count)
    throw std::logic_error("synthesizer: targets do not match the poses");
  std::unique_ptr<CameraProvider> cameras;
  if (views) {
    cameras = makeCameras(profile_, *views);
    if (targets.views != cameras->viewsPerPose() || targets.width != views->width ||
        targets.height != views->height)
      throw std::logic_error("synthesizer: targets do not match the views");
  } else if (targets.views != 0) {
    throw std::logic_error("synthesizer: targets want views but none were given");
  }
  targets.order = jointOrder(options_.joint_order);
  std::unique_ptr<PoseSource> source =
      makeArrayPoseSource("poses", profile_, poses.poses, poses.count, poses.shapes, poses.ids,
                          poses.first_index, options_.clamp);
  if (poses.count == 0) return;
  std::unique_ptr<OutputSink> sink = makeArraySink(targets);
  RunContext run;
  run.hand = options_.hand;
  run.joint_order = options_.joint_order;
  run.shapes = poses.shapes != nullptr;
  run.first_index = poses.first_index;
  run.shard_first = poses.first_index;
  run.topo = &topo_;
  run.profile = &profile_;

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
  PipelineInput input;
  input.hand = options_.hand;
  input.side_seed = poses.side_seed;
  input.source = source.get();
  source->next(input.first_chunk, kChunk);
  input.evaluator = evaluator_.get();
  input.profile = &profile_;
  input.cameras = cameras.get();
  input.sinks = {sink.get()};
  input.chunk = kChunk;
  input.stop_on_signal = false; // the caller's signals are its own (Python's KeyboardInterrupt)
  runPipeline(input);
  SinkTotals totals;
  sink->finish(totals);
}

} // namespace hs
