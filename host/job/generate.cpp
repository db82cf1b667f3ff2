#include "host/job/generate.h"
#include "host/job/grasp.h"

#include "host/job/assembly.h"
#include "host/job/interrupt.h"
#include "host/job/progress.h"
#include "host/job/sample.h"
#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/hash.h"
#include "host/util/json_text.h"

#include <chrono>
#include <cinttypes>

namespace hs {

namespace {

std::string runRecord(const RunSpec& spec, const RunParts& parts, const RunPoses& poses) {
  char profile_hash[32];
  std::snprintf(profile_hash, sizeof profile_hash, "%016" PRIx64,
                fnv1a64(readFile(parts.profile->origin)));
  return runRecordJson(spec, *parts.profile, poses.sampler(), parts.eval.evaluator->name(),
                       profile_hash, parts.files, poses.first, poses.n, poses.lo, poses.hi);
}

RunDirectory::Claim claimOf(const RunSpec& spec) {
  return spec.resume      ? RunDirectory::Claim::kResume
         : spec.overwrite ? RunDirectory::Claim::kOverwrite
                          : RunDirectory::Claim::kFresh;
}

// Runs the pipeline; every sink is finished also when it fails (what is complete stays listed).
PipelineStats runAndFinish(PipelineInput& input, RunParts& parts, SinkTotals& totals) {
  PipelineStats stats;
  try {
    stats = runPipeline(input);
  } catch (...) {
    for (const auto& sink : parts.sinks) {
      try {
        sink->finish(totals);
      } catch (...) {
      }
    }
    throw;
  }
  for (const auto& sink : parts.sinks) sink->finish(totals);
  return stats;
}

// dataset.json, beside the manifest of a complete run: the annotation contract, and what made
// the poses.
// dataset.json's "background" (empty without one).
std::string backgroundRecord(const RunSpec& spec) {
  if (spec.background.kind == BackgroundKind::kNone) return "";
  // A file's spec follows its rule's name (its name and ranges).
  const std::string file =
      spec.background.origin.empty() ? "" : ",\"file\":" + spec.background.json();
  return ",\"background\":{\"kind\":\"" + backgroundNames()[size_t(spec.background.kind)] + "\"" +
         file + ",\"seed\":" + std::to_string(spec.sensor_seed) +
         ",\"part_id\":" + std::to_string(backgroundPartId()) +
         ",\"description\":\"a plane drawn behind or under the hand in every view, its pixels "
         "part part_id; each view record's background gives it (kind, normal, offset_mm: the "
         "plane normal . p = offset_mm in camera space, mm); boxes, visibility and framing are "
         "the hand's\"}";
}

// dataset.json's "object" (empty without one).
std::string objectRecord(const RunSpec& spec) {
  if (spec.object == ObjectKind::kNone) return "";
  char tolerance[32];
  std::snprintf(tolerance, sizeof tolerance, "%g", kGraspToleranceMm);
  return ",\"object\":{\"kind\":\"" + objectKindNames()[size_t(spec.object)] +
         "\",\"seed\":" + std::to_string(spec.sensor_seed) +
         ",\"grasp\":" + (spec.grasp ? "true" : "false") +
         ",\"part_id\":" + std::to_string(objectPartId()) +
         ",\"description\":\"a rigid primitive in every pose's scene, its pixels part part_id in "
         "the part map; each pose record's object gives it (kind, placement, size_mm, centre_mm "
         "and rotation in the hand's frame, clearance_mm from the hand's surface); the maps' "
         "part.amodal channel is the hand's part map with nothing occluding it; visibility "
         "counts the object as an occluder; boxes and framing are the hand's; the meshes are the "
         "hand's; with grasp the fingers were closed onto it: the pose records' dofs are the "
         "closed poses and object.contacts gives each finger's (thumb .. little) nearest point "
         "and its gap_mm to the surface, touching within tolerance_mm\",\"tolerance_mm\":" +
         tolerance + "}";
}

// dataset.json's "hands" (empty with one).
std::string handsRecord(const RunSpec& spec) {
  if (spec.hands != 2) return "";
  return ",\"hands\":{\"count\":2,\"seed\":" + std::to_string(spec.sensor_seed) +
         ",\"keypoints\":\"42: the right hand's 21, then the left hand's 21 (InterHand2.6M's "
         "order of hands), each hand's in the joint order\",\"left_part_offset\":" +
         std::to_string(kSecondHandPartOffset) +
         ",\"description\":\"every pose's scene has a second hand, a left one, beside the "
         "pose's right hand: its record second_hand gives its dofs (of its right-hand mirror "
         "image), its arrangement (facing, stacked, side, crossing), draws and the two hands' "
         "penetration_mm; its part ids are the hand's plus left_part_offset; each view's bbox is "
         "the right hand's, bbox_left the left's; visibility counts both hands as occluders; "
         "its mesh is meshes/<index>_left.*\"}";
}

// dataset.json's "arm" (empty with the stub).
std::string armRecord(const RunParts& parts) {
  if (!parts.arm) return "";
  char length[32];
  std::snprintf(length, sizeof length, "%g", kArmLengthMm);
  return std::string(",\"arm\":{\"kind\":\"long\",\"length_mm\":") + length +
         ",\"description\":\"the views draw the forearm continued straight past its end for "
         "length_mm, in place of its end dome (part forearm); the meshes keep the profile's "
         "forearm; boxes and framing ignore the forearm\"}";
}

void writeDatasetRecord(const RunSpec& spec, const RunParts& parts, const RunPoses& poses,
                        const RunDirectory& dir) {
  const std::string extra =
      ",\"tess\":" + std::to_string(spec.tess) + ",\"first\":" + std::to_string(spec.rows.first) +
      "," + conventionsJson(spec.outputs, spec.hand, spec.joint_order) +
      (spec.sensor.ideal() ? std::string()
                           : ",\"sensor\":{\"model\":" + spec.sensor.json() +
                                 ",\"seed\":" + std::to_string(spec.sensor_seed) + "}") +
      backgroundRecord(spec) + objectRecord(spec) + handsRecord(spec) + armRecord(parts);
  AtomicFile record(dir.dir() + "/" + dir.names().dataset(), /*sync=*/true);
  if (poses.sampler()) {
    record.write(samplerRecordJson(*poses.sampler(), poses.totals(), extra));
  } else {
    std::string path;
    appendJsonString(path, spec.poses_path);
    record.write("{" + recordHeaderFields(*parts.profile) + ",\"poses\":" + path + extra + "}\n");
  }
  record.commit();
}

GenerateReport report(const PipelineStats& stats, const SinkTotals& totals, const RunParts& parts,
                      const RunPoses& poses, const PoseSource& source, size_t resumed,
                      std::chrono::steady_clock::time_point start) {
  GenerateReport r;
  r.poses = stats.poses;
  r.resumed = resumed;
  r.files = stats.files + totals.files;
  r.bytes = stats.bytes + totals.bytes;
  r.clamped = source.clampedCount();
  r.rejected_draws = poses.totals().rejected_draws;
  r.unresolved = poses.totals().unresolved;
  r.backend = parts.eval.evaluator->name();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.read_s = stats.read_s;
  r.compute_s = stats.compute_s;
  r.write_s = stats.write_s;
  r.record_s = stats.record_s;
  return r;
}

} // namespace

GenerateReport runGenerate(const RunSpec& spec, std::FILE* log) {
  const auto start = std::chrono::steady_clock::now();
  std::FILE* notes = spec.quiet ? nullptr : log;
  // Describe and assemble: everything that can be checked before writing (profile, cameras,
  // back end, the poses' first chunk).
  spec.validate();
  RunParts parts = assembleRun(spec);
  if (notes && !parts.eval.notice.empty())
    std::fprintf(notes, "handsynth: %s\n", parts.eval.notice.c_str());
  RunPoses poses(spec, *parts.profile);
  std::unique_ptr<PoseSource> source = poses.open(poses.lo);
  PoseBatch first_chunk;
  source->next(first_chunk, spec.chunk);
  // A pose file's second hand is rendered with --hands 2 only (without it: drawn per pose).
  if (source->hasSecondHand() && spec.hands != 2)
    throw Error(spec.poses_path + ": has a second hand's columns (left_*): give --hands 2");
  // Claim the directory; continue after what an earlier run of the same command completed.
  const RunDirectory dir(spec.out_dir, spec.shard, runRecord(spec, parts, poses), claimOf(spec),
                         notes);
  if (dir.resumed() > 0) {
    poses.resumeAfter(dir.resumed(), dir.prior());
    source = poses.open(poses.lo + dir.resumed());
    source->next(first_chunk, spec.chunk);
  }
  // Run.
  RunContext& run = parts.context;
  run.shapes = source->hasShapes();
  run.times = source->hasTimes();
  run.first_index = poses.first;
  run.shard_first = poses.lo;
  run.resume_poses = dir.resumed();
  run.resume_manifest_bytes = dir.resumed() ? dir.prior().complete_bytes : 0;
  std::vector<OutputSink*> sinks;
  for (const auto& sink : parts.sinks) sink->begin(run), sinks.push_back(sink.get());
  Progress progress(notes, source->totalHint());
  PipelineInput input = pipelineInput(*parts.profile, *parts.eval.evaluator, parts.cameras.get(),
                                      sinks, spec.hand, spec.sample ? spec.sample->seed : 0,
                                      *source, std::move(first_chunk), spec.chunk);
  input.out_dir = spec.out_dir;
  input.progress = &progress;
  input.sensor = parts.sensor.get();
  input.sensor_seed = spec.sensor_seed;
  input.background = spec.background;
  input.background_seed = spec.sensor_seed;
  input.arm = parts.arm.get();
  input.object = spec.object;
  input.object_seed = spec.sensor_seed;
  input.grasp = spec.grasp;
  input.second_hands = parts.second_hands.get();
  SinkTotals totals;
  const PipelineStats stats = runAndFinish(input, parts, totals);
  progress.update(stats.poses, true);
  // Report: a stop by a signal or a bad row names what is complete; a complete run gets its
  // dataset record.
  const std::string listed =
      "complete and listed in " + spec.out_dir + "/" + dir.names().manifest();
  if (stats.interrupted)
    throw Interrupted(stats.interrupted, "stopped by " + signalName(stats.interrupted) + " after " +
                                             std::to_string(dir.resumed() + stats.poses) + " of " +
                                             std::to_string(poses.hi - poses.lo) + " poses (" +
                                             listed +
                                             "); run the same command with --resume to continue");
  writeDatasetRecord(spec, parts, poses, dir);
  const GenerateReport r = report(stats, totals, parts, poses, *source, dir.resumed(), start);
  if (spec.rows.clamp && notes) std::fprintf(notes, "handsynth: clamped %zu values\n", r.clamped);
  if (!stats.input_error.empty())
    throw Error(stats.input_error + " (stopped; the " + std::to_string(stats.poses) +
                " poses before it are " + listed + ")");
  return r;
}

} // namespace hs
