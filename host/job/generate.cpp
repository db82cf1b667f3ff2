#include "host/job/generate.h"

#include "host/job/pipeline.h"
#include "host/job/progress.h"
#include "host/job/sample.h"
#include "host/poses/pose_source.h"
#include "host/render/camera_provider.h"
#include "host/render/keypoints.h"
#include "host/render/sampled_cameras.h"
#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/json_text.h"

#include <algorithm>
#include <chrono>
#include <memory>

namespace hs {

namespace {

// What the library can check of the options themselves (the CLI checks its flags first).
void checkOptions(const GenerateOptions& opt) {
  if (opt.tess < kMinTess || opt.tess > kMaxTess)
    throw Error("tessellation " + std::to_string(opt.tess) + " outside " +
                std::to_string(kMinTess) + ".." + std::to_string(kMaxTess));
  if (opt.out_dir.empty()) throw Error("output directory: empty path");
  if (opt.chunk == 0) throw Error("chunk size must be >= 1");
  if (opt.sample && !opt.poses_path.empty())
    throw Error("--poses and --sample: give one pose source, not both");
  if (!opt.sample && opt.poses_path.empty()) throw Error("no poses: give --poses or --sample");
  if (opt.hand != HandSide::kRight && opt.outputs.controlnets)
    throw Error("--controlnets: not written for left hands yet (--hand left or both)");
}

// The annotation contract (README "Outputs"), stated in every run's dataset.json.
std::string conventionsJson(const OutputOptions& outputs, HandSide hand,
                            const std::string& joint_order) {
  std::string s = "\"conventions\":{";
  auto text = [&](const char* key, const char* value) {
    appendKey(s, key);
    appendJsonString(s, value);
    s += ',';
  };
  text("units", "millimetres; angles in degrees (dofs)");
  text("hand", hand == HandSide::kRight  ? "right"
               : hand == HandSide::kLeft ? "left: the right hand mirrored in x (hand space), "
                                           "triangles wound the other way, cameras mirrored"
                                         : "both: per pose (the record's side); a left hand is "
                                           "the right hand mirrored in x, triangles wound the "
                                           "other way, cameras mirrored");
  text("hand_frame", "wrist point 0 at the origin, fingers toward -z, the back of the hand "
                     "toward +y, the thumb on the -x side");
  text("camera", "OpenCV: x right, y down, z forward along the optical axis; pixel (i, j) "
                 "covers [i, i+1) x [j, j+1), (0, 0) the top-left corner; u = fx x / z + cx");
  text("camera_from_hand", "row-major 4x4 rigid transform taking hand-space points (mm) to "
                           "camera space: p_camera = camera_from_hand * p_hand");
  text("depth", "z-depth along the optical axis in mm (not the distance to the camera centre)");
  text("depth_background", "EXR Z: +infinity; 16-bit PNG: 0");
  appendKey(s, "depth_png16_scale_mm");
  appendDouble(s, outputs.depth_png16 ? kPng16DepthScaleMm : 0.0);
  s += ',';
  text("normals", "unit, camera space (EXR N.X N.Y N.Z); background 0, 0, 0");
  text("joint_order", joint_order.c_str());
  appendKey(s, "joints");
  s += '[';
  for (size_t j = 0; j < keypointNames().size(); ++j) {
    if (j) s += ',';
    appendJsonString(s, keypointNames()[size_t(jointOrder(joint_order)[j])]);
  }
  s += "],";
  text("keypoints", "joint centres; the five tips on the skin (the tip caps' apexes); 2-D "
                    "keypoints in pixels, visible = not occluded in the view's depth map");
  appendKey(s, "part_ids");
  s += '[';
  for (size_t p = 0; p < partNames().size(); ++p) {
    if (p) s += ',';
    appendJsonString(s, partNames()[p]);
  }
  s += "]}";
  return s;
}

} // namespace

GenerateReport runGenerate(const GenerateOptions& opt, std::FILE* log) {
  const auto start = std::chrono::steady_clock::now();
  std::FILE* notes = opt.quiet ? nullptr : log;
  checkOptions(opt);

  // Everything that can be checked before writing: profile, cameras, back end, first chunk.
  const HandProfile profile = loadProfile(opt.profile);
  const Topology topo = buildTopology(opt.tess, profile.rig);
  std::vector<std::unique_ptr<OutputSink>> sinks = makeSinks(opt.outputs);
  bool want_views = false;
  for (const auto& sink : sinks) want_views |= sink->views() != ViewNeed::kNone;
  std::unique_ptr<CameraProvider> cameras;
  if (want_views && opt.views > 0)
    cameras = std::make_unique<SampledCameras>(
        profile, CameraSampling{opt.camera_setup, opt.views, opt.camera_seed, opt.width, opt.height,
                                opt.fit, opt.min_pixels});
  else if (want_views)
    cameras = std::make_unique<FixedCameras>(loadCameras(opt.cameras, opt.width, opt.height));
  std::unique_ptr<PoseSampler> sampler;
  SamplerTotals sampled;
  std::unique_ptr<PoseSource> source;
  if (opt.sample) {
    sampler = std::make_unique<PoseSampler>(
        profile, *opt.sample,
        opt.sample->max_penetration_mm > 0 ? makePenetrationCheck(profile) : PenetrationCheck());
    const size_t total = opt.sample->count;
    const size_t first = std::min(opt.rows.first, total);
    source = makeSamplerSource(*sampler, first, std::min(opt.rows.count, total - first), &sampled);
  } else {
    source = openPoseFile(opt.poses_path, profile, opt.rows);
  }
  EvaluatorChoice eval = makeEvaluator(opt.backend, topo, opt.cl_device);
  if (notes && !eval.notice.empty()) std::fprintf(notes, "handsynth: %s\n", eval.notice.c_str());

  PipelineInput input;
  input.source = source.get();
  input.hand = opt.hand;
  input.side_seed = opt.sample ? opt.sample->seed : 0;
  source->next(input.first_chunk, opt.chunk); // a bad first chunk: nothing written yet

  makeDirectories(opt.out_dir);
  jointOrder(opt.joint_order); // checked before anything is written
  RunContext run{opt.out_dir,        opt.hand,       opt.joint_order, source->hasShapes(),
                 source->hasTimes(), opt.rows.first, &topo,           &profile};
  for (const auto& sink : sinks) sink->begin(run);

  Progress progress(notes, source->totalHint());
  input.evaluator = eval.evaluator.get();
  input.profile = &profile;
  input.cameras = cameras.get();
  for (const auto& sink : sinks) input.sinks.push_back(sink.get());
  input.out_dir = opt.out_dir;
  input.chunk = opt.chunk;
  input.progress = &progress;

  SinkTotals totals;
  PipelineStats stats;
  try {
    stats = runPipeline(input);
  } catch (...) {
    // A failed write (full disk, permissions): what is complete stays listed, then report.
    for (const auto& sink : sinks) {
      try {
        sink->finish(totals);
      } catch (...) {
      }
    }
    throw;
  }
  for (const auto& sink : sinks) sink->finish(totals);
  progress.update(stats.poses, true);
  {
    // The run record beside the manifest: the annotation contract, and what made the poses.
    std::string extra = ",\"tess\":" + std::to_string(opt.tess) +
                        ",\"first\":" + std::to_string(opt.rows.first) + "," +
                        conventionsJson(opt.outputs, opt.hand, opt.joint_order);
    AtomicFile record(opt.out_dir + "/dataset.json");
    if (sampler) {
      record.write(samplerRecordJson(*sampler, sampled, extra));
    } else {
      std::string poses;
      appendJsonString(poses, opt.poses_path);
      record.write("{" + recordHeaderFields(profile) + ",\"poses\":" + poses + extra + "}\n");
    }
    record.commit();
  }

  GenerateReport report;
  report.poses = stats.poses;
  report.files = stats.files + totals.files;
  report.bytes = stats.bytes + totals.bytes;
  report.clamped = source->clampedCount();
  report.rejected_draws = sampled.rejected_draws;
  report.unresolved = sampled.unresolved;
  report.backend = eval.evaluator->name();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report.read_s = stats.read_s;
  report.compute_s = stats.compute_s;
  report.write_s = stats.write_s;
  report.record_s = stats.record_s;
  if (opt.rows.clamp && notes)
    std::fprintf(notes, "handsynth: clamped %zu values\n", report.clamped);
  if (!stats.input_error.empty())
    throw Error(stats.input_error + " (stopped; the " + std::to_string(stats.poses) +
                " poses before it are complete and listed in " + opt.out_dir + "/manifest.jsonl)");
  return report;
}

} // namespace hs
