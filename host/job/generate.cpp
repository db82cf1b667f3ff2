#include "host/job/generate.h"

#include "host/job/interrupt.h"
#include "host/job/pipeline.h"
#include "host/job/progress.h"
#include "host/job/sample.h"
#include "host/poses/pose_source.h"
#include "host/render/camera_provider.h"
#include "host/render/keypoints.h"
#include "host/render/sampled_cameras.h"
#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/hash.h"
#include "host/util/json_text.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <filesystem>
#include <memory>
#include <sys/stat.h>

#ifndef HANDSYNTH_VERSION
#define HANDSYNTH_VERSION "unknown"
#endif

namespace hs {

namespace {

bool isRegularFile(const std::string& path) {
  struct stat st;
  return path != "-" && ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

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
  if (opt.resume && opt.overwrite)
    throw Error("--resume and --overwrite: continue the run, or replace it, not both");
  if (!opt.sample && !isRegularFile(opt.poses_path) && (opt.resume || opt.shard.sharded()))
    throw Error(std::string(opt.resume ? "--resume" : "--shard") + ": " + opt.poses_path +
                " is not a regular file (a pipe or standard input is read once; its poses "
                "cannot be read again to continue or to split)");
}

// The run record (<out>/run<suffix>.json): everything that decides the bytes of the outputs, so
// that --resume can tell the same run from another (host/job/run_dir.h). Not the thread count
// or the chunk size: outputs do not depend on them.
// Also the run's poses [first, first + n) and this shard's slice [lo, hi) of them.
std::string runRecordJson(const GenerateOptions& opt, const HandProfile& profile,
                          const PoseSampler* sampler, const std::string& backend,
                          const std::string& profile_hash, const RunFileList& files,
                          size_t first, size_t n, size_t lo, size_t hi) {
  auto hex = [](uint64_t h) {
    char text[32];
    std::snprintf(text, sizeof text, "%016" PRIx64, h);
    return std::string(text);
  };
  nlohmann::json r;
  r["program"] = "handsynth";
  r["version"] = HANDSYNTH_VERSION;
  r["profile"] = profile.name;
  r["profile_fnv1a64"] = profile_hash;
  r["tess"] = opt.tess;
  r["backend"] = backend;
  const OutputOptions& o = opt.outputs;
  r["outputs"] = {{"mesh", int(o.mesh)},
                  {"maps", o.maps},
                  {"depth_png16", o.depth_png16},
                  {"exr_codec", exrCodecName(o.exr_codec)},
                  {"exr_zip_level", o.exr_zip_level},
                  {"float_normals", o.float_normals},
                  {"geometry_image", o.geometry_image},
                  {"preview", o.preview},
                  {"contact_sheet_poses", o.contact_sheet_poses},
                  {"controlnets", o.controlnets}};
  // Outputs added later are recorded only when on, so earlier runs' records stay comparable.
  if (o.depth_exr) r["outputs"]["depth_exr"] = true;
  if (o.preview_keypoints) r["outputs"]["preview_keypoints"] = true;
  r["size"] = {opt.width, opt.height};
  if (opt.views > 0) {
    r["cameras"] = {{"views", opt.views},
                    {"setup", opt.camera_setup},
                    {"fit", opt.fit},
                    {"min_pixels", opt.min_pixels},
                    {"seed", opt.camera_seed}};
  } else {
    r["cameras"] = {{"spec", opt.cameras}};
    if (opt.cameras.find(".json") != std::string::npos)
      r["cameras"]["fnv1a64"] = hex(fileFnv1a64(opt.cameras));
  }
  r["joint_order"] = opt.joint_order;
  r["hand"] = int(opt.hand);
  r["clamp"] = opt.rows.clamp;
  r["range"] = {opt.rows.first, opt.rows.count == SIZE_MAX ? -1 : (long long)opt.rows.count};
  if (sampler)
    r["sampler"] = nlohmann::json::parse(sampler->settingsJson());
  else if (isRegularFile(opt.poses_path))
    r["poses"] = {{"path", opt.poses_path}, {"fnv1a64", hex(fileFnv1a64(opt.poses_path))}};
  else // a pipe is read once: not hashed (and such a run cannot be resumed)
    r["poses"] = {{"path", opt.poses_path}, {"fnv1a64", "not a regular file"}};
  r["poses_in_run"] = {first, n};
  r["shard"] = {opt.shard.index, opt.shard.count};
  r["slice"] = {lo, hi};
  r["files"] = runFilesJson(files);
  return r.dump(1) + "\n";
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
  if (outputs.depth_exr)
    text("depth_exr", "maps/<index>_<camera>_depth.exr (the view's depth_exr): one FLOAT channel "
                      "Y equal to the map file's Z (mm, +infinity background), for image "
                      "readers that take only R, G, B, A or Y (OpenCV)");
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
  // The run's poses [first, first + n): the asked range of the samples or of the file; this
  // shard's slice of them [lo, hi); a source from pose `from` on.
  size_t first = 0, n = 0;
  auto openSource = [&](size_t from, size_t to) {
    if (sampler) return makeSamplerSource(*sampler, from, to - from, &sampled);
    PoseFileOptions rows = opt.rows;
    rows.first = from;
    rows.count = to - from;
    return openPoseFile(opt.poses_path, profile, rows);
  };
  if (opt.sample) {
    sampler = std::make_unique<PoseSampler>(
        profile, *opt.sample,
        opt.sample->max_penetration_mm > 0 ? makePenetrationCheck(profile) : PenetrationCheck());
    const size_t total = opt.sample->count;
    first = std::min(opt.rows.first, total);
    n = std::min(opt.rows.count, total - first);
    source = makeSamplerSource(*sampler, first, n, &sampled);
  } else {
    source = openPoseFile(opt.poses_path, profile, opt.rows);
    first = opt.rows.first;
    n = source->totalHint();
    if (opt.shard.sharded() && n == 0)
      throw Error(opt.poses_path + ": --shard needs a regular pose file (its rows are counted "
                                   "to split them into shards)");
  }
  const size_t lo = opt.shard.sliceBegin(first, n), hi = opt.shard.sliceEnd(first, n);
  if (opt.shard.sharded()) source = openSource(lo, hi);
  EvaluatorChoice eval = makeEvaluator(opt.backend, topo, opt.cl_device);
  if (notes && !eval.notice.empty()) std::fprintf(notes, "handsynth: %s\n", eval.notice.c_str());

  PipelineInput input;
  input.hand = opt.hand;
  input.side_seed = opt.sample ? opt.sample->seed : 0;
  source->next(input.first_chunk, opt.chunk); // a bad first chunk: nothing written yet
  jointOrder(opt.joint_order);                // checked before anything is written
  char profile_hash[32];
  std::snprintf(profile_hash, sizeof profile_hash, "%016" PRIx64,
                fnv1a64(readFile(profile.origin)));
  const RunNames names = runNames(opt.shard);
  RunContext run;
  run.out_dir = opt.out_dir;
  run.hand = opt.hand;
  run.joint_order = opt.joint_order;
  run.names = names;
  if (cameras) run.view_names = cameras->viewNames();
  RunFileList listed; // what the sinks write, named in the record
  {
    RunContext pattern = run;
    pattern.names.suffix = "{shard}";
    for (const auto& sink : sinks) sink->listFiles(pattern, listed);
  }
  const std::string record = runRecordJson(opt, profile, sampler.get(), eval.evaluator->name(),
                                           profile_hash, listed, first, n, lo, hi);
  const RunFiles own = runFilesOf(record, names);

  // Another run in the directory (another shard layout, another run's shards, a whole run
  // beside shards) is never touched unless --overwrite: then it is removed first. Shards of
  // this same run (records equal but for the shard) share the directory. Checked before the
  // lock too, so a refused run leaves nothing behind.
  const nlohmann::json identity = runIdentity(nlohmann::json::parse(record));
  auto otherRuns = [&] {
    std::vector<FoundRun> others;
    std::error_code ec;
    if (!std::filesystem::is_directory(opt.out_dir, ec)) return others;
    for (FoundRun& found : findRuns(opt.out_dir)) {
      if (found.names.suffix == names.suffix) continue; // this run's names: below
      const bool sibling =
          found.record && opt.shard.sharded() && found.shard.count == opt.shard.count &&
          runIdentity(nlohmann::json::parse(found.record_text, nullptr, false)) == identity;
      if (!sibling) others.push_back(std::move(found));
    }
    if (!others.empty() && !opt.overwrite) {
      const FoundRun& other = others[0];
      throw Error(opt.out_dir + ": holds the outputs of another run (" +
                  (other.record ? other.names.record() : other.names.manifest()) +
                  (others.size() > 1 ? " and " + std::to_string(others.size() - 1) + " more" : "") +
                  "); --overwrite replaces them");
    }
    return others;
  };
  otherRuns();
  // The directory: one writer (the lock), and what an earlier run left in it.
  makeDirectories(opt.out_dir);
  RunLock lock(opt.out_dir, names.lock());
  const std::vector<FoundRun> others = otherRuns();
  {
    // Every path that can be checked before the first write (a directory named like the
    // manifest, a file named like a folder).
    std::vector<std::string> files = {names.manifest(), names.record(), names.dataset()};
    std::vector<std::string> folders;
    for (const std::string& f : own.batch)
      (f.find('/') == std::string::npos ? files : folders).push_back(f);
    for (std::string& f : folders) f.resize(f.rfind('/'));
    for (const std::string& p : own.per_pose)
      if (p.find('/') != std::string::npos) folders.push_back(p.substr(0, p.rfind('/')));
    checkOutputPaths(opt.out_dir, files, folders);
  }
  for (const FoundRun& other : others) {
    RunLock other_lock(opt.out_dir, other.names.lock()); // not while it runs
    removeRunOutputs(opt.out_dir, runFilesOf(other.record_text, other.names));
    std::remove((opt.out_dir + "/" + other.names.lock()).c_str()); // its lock, held here
  }
  const PriorRun prior = inspectPriorRun(opt.out_dir, names, lo);
  size_t resumed = 0;
  if (prior.any() && opt.resume) {
    if (!prior.record)
      throw Error(opt.out_dir + ": --resume: no run record (" + names.record() +
                  ") beside the manifest: not a run that can be resumed");
    const std::string diff = recordDifference(prior.record_text, record);
    if (!diff.empty())
      throw Error(opt.out_dir + ": --resume: this command is not the run the directory holds (" +
                  names.record() + "):\n" + diff + "run the same command, or --overwrite");
    resumed = std::min(prior.complete, hi - lo);
  } else if (prior.any() && opt.overwrite) {
    // Exactly the old run's files: what its manifest lists and its record names.
    removeRunOutputs(opt.out_dir, runFilesOf(prior.record_text, names));
  } else if (prior.any()) {
    throw Error(opt.out_dir + ": holds the outputs of another run (" +
                (prior.manifest
                     ? names.manifest() + " lists " + std::to_string(prior.complete) + " poses"
                     : names.record()) +
                "); --overwrite replaces them, --resume continues that run");
  }
  const size_t stale = removeStaleTemporaries(opt.out_dir, own);
  if (notes && stale)
    std::fprintf(notes, "handsynth: removed %zu temporary files of a killed run\n", stale);
  if (resumed == 0) writeFileAtomic(opt.out_dir + "/" + names.record(), record);
  if (resumed > 0) {
    // Continue after the poses already listed: the same poses, the same files.
    // The totals: the earlier run's listed samples, not the checking draw of the first chunk.
    sampled.samples = resumed;
    sampled.rejected_draws = prior.rejected_draws;
    sampled.unresolved = prior.unresolved;
    source = openSource(lo + resumed, hi);
    source->next(input.first_chunk, opt.chunk);
    if (notes)
      std::fprintf(notes, "handsynth: resuming after %zu complete poses of %zu\n", resumed,
                   hi - lo);
  }
  input.source = source.get();

  run.shapes = source->hasShapes();
  run.times = source->hasTimes();
  run.first_index = first;
  run.resume_poses = resumed;
  run.resume_manifest_bytes = resumed ? prior.complete_bytes : 0;
  run.shard_first = lo;
  run.topo = &topo;
  run.profile = &profile;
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
  if (stats.interrupted) {
    // Everything read went through and is listed; no dataset.json: the run is not complete.
    throw Interrupted(stats.interrupted,
                      "stopped by " + signalName(stats.interrupted) + " after " +
                          std::to_string(resumed + stats.poses) + " of " + std::to_string(hi - lo) +
                          " poses (complete and listed in " + opt.out_dir + "/" + names.manifest() +
                          "); run the same command with --resume to continue");
  }
  {
    // The run record beside the manifest: the annotation contract, and what made the poses.
    std::string extra = ",\"tess\":" + std::to_string(opt.tess) +
                        ",\"first\":" + std::to_string(opt.rows.first) + "," +
                        conventionsJson(opt.outputs, opt.hand, opt.joint_order);
    AtomicFile record(opt.out_dir + "/" + names.dataset(), /*sync=*/true);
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
  report.resumed = resumed;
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
                " poses before it are complete and listed in " + opt.out_dir + "/" +
                names.manifest() + ")");
  return report;
}

} // namespace hs
