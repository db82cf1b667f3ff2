#include "host/job/run_spec.h"

#include "host/util/error.h"
#include "host/util/file_util.h"

#include <nlohmann/json.hpp>

#include <stdexcept>

#include <cinttypes>
#include <sys/stat.h>

#ifndef HANDSYNTH_VERSION
#define HANDSYNTH_VERSION "unknown"
#endif

namespace hs {

bool isRegularFile(const std::string& path) {
  struct stat st;
  return path != "-" && ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

void RunSpec::validate() const {
  const RunSpec& opt = *this;
  checkTess(opt.tess);
  if (opt.out_dir.empty()) throw Error("output directory: empty path");
  if (opt.chunk == 0) throw Error("chunk size must be >= 1");
  if (opt.sample && !opt.poses_path.empty())
    throw Error("--poses and --sample: give one pose source, not both");
  if (!opt.sample && opt.poses_path.empty()) throw Error("no poses: give --poses or --sample");
  if (opt.hand != HandSide::kRight && opt.outputs.controlnets)
    throw Error("--controlnets: not written for left hands yet (--hand left or both)");
  if (opt.outputs.sensor_depth != !opt.sensor.ideal())
    throw std::logic_error("RunSpec: outputs.sensor_depth must be set exactly when the sensor is "
                           "not ideal");
  if (opt.hands != 1 && opt.hands != 2) throw Error("--hands: 1 or 2");
  if (opt.hands == 2) {
    if (opt.hand != HandSide::kRight)
      throw Error("--hands 2: the first hand is a right hand and the second a left one (leave "
                  "out --hand)");
    if (opt.grasp)
      throw Error("--hands 2 with --grasp: not yet (a grasp closes one hand onto its object)");
    if (opt.outputs.controlnets) throw Error("--hands 2: --controlnets are not written for it");
    if (opt.outputs.mesh == MeshFormat::kNpy)
      throw Error("--hands 2: --mesh npy holds one hand per pose (use ply or obj)");
  }
  if (opt.grasp && opt.object == ObjectKind::kNone)
    throw Error("--grasp closes the fingers onto an object: give --object too");
  if (opt.resume && opt.overwrite)
    throw Error("--resume and --overwrite: continue the run, or replace it, not both");
  if (!opt.sample && !isRegularFile(opt.poses_path) && (opt.resume || opt.shard.sharded()))
    throw Error(std::string(opt.resume ? "--resume" : "--shard") + ": " + opt.poses_path +
                " is not a regular file (a pipe or standard input is read once; its poses "
                "cannot be read again to continue or to split)");
}

bool hasForearm(const HandProfile& profile) {
  return profile.rig.palm_rule == HS_PALM_SHEET && profile.rig.forearm_length > 0;
}

ArmKind runArm(const RunSpec& spec, const HandProfile& profile) {
  return resolveArm(spec.arm, spec.view.views > 0, hasForearm(profile));
}

std::string runRecordJson(const RunSpec& opt, const HandProfile& profile,
                          const PoseSampler* sampler, const std::string& backend,
                          const std::string& profile_hash, const RunFileList& files, size_t first,
                          size_t n, size_t lo, size_t hi) {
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
  r["outputs"] = outputOptionsJson(opt.outputs);
  r["size"] = {opt.view.width, opt.view.height};
  if (opt.view.views > 0) {
    r["cameras"] = {{"views", opt.view.views},
                    {"setup", opt.view.setup},
                    {"fit", opt.view.fit},
                    {"min_pixels", opt.view.min_pixels},
                    {"seed", opt.view.camera_seed}};
  } else {
    r["cameras"] = {{"spec", opt.view.cameras}};
    if (opt.view.cameras.find(".json") != std::string::npos)
      r["cameras"]["fnv1a64"] = hex(fileFnv1a64(opt.view.cameras));
  }
  if (!opt.sensor.ideal())
    r["sensor"] = {{"model", nlohmann::json::parse(opt.sensor.json())}, {"seed", opt.sensor_seed}};
  if (!opt.background.origin.empty())
    r["background"] = {{"file", nlohmann::json::parse(opt.background.json())},
                       {"seed", opt.sensor_seed}};
  else if (opt.background.kind != BackgroundKind::kNone)
    r["background"] = {{"kind", backgroundNames()[size_t(opt.background.kind)]},
                       {"seed", opt.sensor_seed}};
  if (opt.hands == 2) r["hands"] = {{"count", 2}, {"seed", opt.sensor_seed}};
  if (opt.object != ObjectKind::kNone)
    r["object"] = {{"kind", objectKindNames()[size_t(opt.object)]},
                   {"seed", opt.sensor_seed},
                   {"grasp", opt.grasp}};
  if (runArm(opt, profile) == ArmKind::kLong)
    r["arm"] = {{"kind", "long"}, {"length_mm", kArmLengthMm}};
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

} // namespace hs
