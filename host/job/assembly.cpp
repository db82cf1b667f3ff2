#include "host/job/assembly.h"

#include "host/eval/posed_mesh.h"
#include "host/job/sample.h"
#include "host/render/keypoints.h"
#include "host/util/error.h"

#include <algorithm>

namespace hs {

RunPoses::RunPoses(const RunSpec& spec, const HandProfile& profile)
    : spec_(spec), profile_(profile) {
  if (spec.sample) {
    sampler_ = std::make_unique<PoseSampler>(
        profile, *spec.sample,
        spec.sample->max_penetration_mm > 0 ? makePenetrationCheck(profile) : PenetrationCheck());
    const size_t total = spec.sample->count;
    first = std::min(spec.rows.first, total);
    n = std::min(spec.rows.count, total - first);
  } else {
    // The file's rows are counted (a regular file; a pipe's count is unknown, 0).
    // Opened once here (a pipe is read once): its rows are counted (0 for a pipe).
    initial_ = openPoseFile(spec.poses_path, profile, spec.rows);
    first = spec.rows.first;
    n = initial_->totalHint();
    if (spec.shard.sharded() && n == 0)
      throw Error(spec.poses_path + ": --shard needs a regular pose file (its rows are counted "
                                    "to split them into shards)");
  }
  lo = spec.shard.sliceBegin(first, n);
  hi = spec.shard.sliceEnd(first, n);
}

std::unique_ptr<PoseSource> RunPoses::open(size_t from) {
  if (sampler_) return makeSamplerSource(*sampler_, from, hi - from, &totals_);
  if (initial_ && from == lo && !spec_.shard.sharded()) return std::move(initial_);
  PoseFileOptions rows = spec_.rows;
  if (spec_.shard.sharded() || from != lo) { // a whole run reads the asked rows as asked
    rows.first = from;
    rows.count = hi - from;
  }
  return openPoseFile(spec_.poses_path, profile_, rows);
}

void RunPoses::resumeAfter(size_t done, const PriorRun& prior) {
  totals_.samples = done;
  totals_.rejected_draws = prior.rejected_draws;
  totals_.unresolved = prior.unresolved;
}

RunParts assembleRun(const RunSpec& spec) {
  RunParts parts;
  parts.profile = std::make_shared<const HandProfile>(loadProfile(spec.profile));
  parts.topo = buildSharedTopology(spec.tess, parts.profile->rig);
  parts.sinks = makeSinks(spec.outputs);
  bool want_views = false;
  for (const auto& sink : parts.sinks) want_views |= sink->views() != ViewNeed::kNone;
  if (want_views) parts.cameras = makeCameraProvider(spec.view);
  parts.eval = makeEvaluator(spec.backend, parts.topo, spec.cl_device);
  if (!spec.sensor.ideal()) parts.sensor = std::make_shared<const SensorModel>(spec.sensor);
  if (want_views && runArm(spec, *parts.profile) == ArmKind::kLong) {
    const PosedBatch rest = posedMesh(*parts.profile, *parts.topo, parts.profile->rest.data());
    parts.arm = std::make_shared<const ArmModel>(makeArmModel(*parts.topo, rest.positions.data()));
  }
  jointOrder(spec.joint_order); // checked before anything is written
  RunContext& run = parts.context;
  run = runContext(parts.profile, parts.topo, spec.hand, spec.joint_order, 0);
  run.out_dir = spec.out_dir;
  run.names = runNames(spec.shard);
  run.hands = spec.hands;
  if (spec.hands == 2)
    parts.second_hands = std::make_shared<const SecondHands>(
        *parts.profile, spec.sensor_seed, makePenetrationCheck(*parts.profile), kPenetrationTess);
  if (parts.cameras) run.view_names = parts.cameras->viewNames();
  RunContext pattern = run;
  pattern.names.suffix = "{shard}";
  for (const auto& sink : parts.sinks) sink->listFiles(pattern, parts.files);
  return parts;
}

RunContext runContext(std::shared_ptr<const HandProfile> profile, SharedTopology topo,
                      HandSide hand, const std::string& joint_order, size_t first_index) {
  RunContext run;
  run.hand = hand;
  run.joint_order = joint_order;
  run.first_index = first_index;
  run.shard_first = first_index;
  run.topo = std::move(topo);
  run.profile = std::move(profile);
  return run;
}

PipelineInput pipelineInput(const HandProfile& profile, Evaluator& evaluator,
                            const CameraProvider* cameras, const std::vector<OutputSink*>& sinks,
                            HandSide hand, uint64_t side_seed, PoseSource& source,
                            PoseBatch first_chunk, size_t chunk) {
  PipelineInput input;
  input.hand = hand;
  input.side_seed = side_seed;
  input.source = &source;
  input.first_chunk = std::move(first_chunk);
  input.evaluator = &evaluator;
  input.profile = &profile;
  input.cameras = cameras;
  input.sinks = sinks;
  input.chunk = chunk;
  return input;
}

} // namespace hs
