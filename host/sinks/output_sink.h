// handsynth: the output seam. Each output (a mesh format, the batched arrays, EXR maps,
// geometry images, previews, control nets, the manifest) is one OutputSink; the pipeline
// (host/job) calls every sink for every pose and knows no file format, and a sink knows no
// pipeline. Sinks are made by makeSinks (host/sinks/sinks.h), in the order they run.
#pragma once

#include "host/model/hand_side.h"
#include "host/model/mesh.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/render/background.h"
#include "host/render/camera.h"
#include "host/render/penetration.h"
#include "host/render/raster.h"
#include "host/render/scene_object.h"

#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace hs {

// Which rasterized views a sink needs; the pipeline rasterizes the most any sink asks for.
enum class ViewNeed { kNone = 0, kFirst = 1, kAll = 2 };

// What every sink knows about the run.

// File names of a run (or of one shard of it) inside its output directory. A shard's manifest,
// record, lock and batch arrays carry "-shard-IIIII-of-NNNNN" (host/job/run_dir.h); per-pose
// files have the same names as in a single run.
struct RunNames {
  std::string suffix; // "" for a whole run
  std::string manifest() const { return "manifest" + suffix + ".jsonl"; }
  std::string record() const { return "run" + suffix + ".json"; }
  std::string dataset() const { return "dataset" + suffix + ".json"; }
  std::string lock() const { return ".handsynth" + suffix + ".lock"; }
  // A batch array: "vertices" -> "vertices<suffix>.npy".
  std::string batch(const std::string& stem) const { return stem + suffix + ".npy"; }
  std::string contactSheet() const { return "previews/contact_sheet" + suffix + ".png"; }
};

// The stem of every per-pose file of pose `index` (PoseResult::name): the index zero-padded to
// six digits ("000042"; more digits past 999999).
std::string poseStem(size_t index);

struct RunContext {
  std::string out_dir; // existing, writable; files go below it
  HandSide hand = HandSide::kRight;
  std::string joint_order = "mediapipe21"; // of the written keypoints (render/keypoints.h)
  bool shapes = false;    // the poses carry hand shapes (PoseResult::shape), recorded per pose
  bool times = false;     // the poses carry timestamps (PoseResult::time_s), recorded per pose
  size_t first_index = 0; // global index of the run's first pose (npy_row 0; a shard's too)
  RunNames names;         // the batch files' names (a shard's carry its suffix)
  // --resume: the poses an earlier run already completed and listed (first_index ..
  // first_index + resume_poses - 1, the first resume_manifest_bytes of the manifest); the
  // sinks keep them and continue after them. shard_first: index of this shard's first pose
  // (row 0 of its batch arrays); first_index when not sharded.
  size_t resume_poses = 0, resume_manifest_bytes = 0;
  size_t shard_first = 0;
  std::vector<std::string> view_names; // the cameras' names, in view order (empty: no views)
  int hands = 1;       // 2: every pose has a second hand (PoseResult::second; host/job/two_hands.h)
  SharedTopology topo; // the run's one topology
  std::shared_ptr<const HandProfile> profile; // its rig (shaped poses: PoseResult::rig)
};

// One rasterized view of a pose.
struct PoseView {
  const Camera* camera;
  const RasterMaps* maps;
  // The sensor's depth of the view (mm, 0 = invalid; host/sensor/sensor.h), or null when the
  // run has no sensor model (ideal).
  const std::vector<float>* sensor = nullptr;
  // The background surface drawn into the maps (host/render/background.h), or null.
  const BackgroundPlane* background = nullptr;
  // With an object in the scene: the part map of the hand alone (nothing occluding it), the
  // same size as maps->part; else null.
  const std::vector<uint32_t>* amodal_part = nullptr;
};

// A pose's second hand (a left hand beside the first, `generate --hands 2`), as the sinks see it.
struct SecondHandView {
  const float* dofs_file = nullptr;   // kNumDofs, file units: its right-hand mirror image's
  const float* dofs_kernel = nullptr; // kDofFloatsPerPose, kernel units
  const HsRig* rig = nullptr;
  MeshView mesh;                // the left hand (mirrored), in the scene's (the first's) frame
  const char* arrangement = ""; // host/job/two_hands.h handArrangementNames()
  int arrangement_id = 0;       // its index there
  int attempts = 1;
  double penetration_mm = 0; // the two hands' parts in each other, deepest
  bool unresolved = false;
};

// One evaluated pose, as the sinks see it (valid during writePose only).
struct PoseResult {
  size_t index = 0;       // global 0-based pose index
  bool left = false;      // a left hand: mesh, joints and cameras mirrored in x (README)
  std::string name;       // zero-padded index, the stem of every per-pose file
  std::string id;         // the input's id, else `name`
  const float* dofs_file; // kNumDofs values, file units (degrees, mm)
  const HsRig* rig;       // the hand's rig: the profile's, or shaped (host/model/shape.h)
  const float* shape;     // kShapeDims factors when the source gives shapes, else null
  double time_s;          // the pose's timestamp (seconds) when the source has them, else < 0
  const std::string* source_fields; // extra record fields from the source (PoseBatch), or null
  const float* dofs_kernel;         // kDofFloatsPerPose values, kernel units
  const float* ctrl;                // kCtrlFloatsPerPose
  const float* joints;              // kJointFloatsPerPose, hand space, mm
  MeshView mesh;
  std::vector<PoseView> views; // rasterized views, in camera order (see ViewNeed)
  // How deep one body of the hand reaches into another (host/render/penetration.h), measured
  // once per pose when a sink wantsPenetration(), else null. A left hand's is its right
  // hand's (the mirror image has the same depths).
  const Penetration* penetration = nullptr;
  // The object in the pose's scene (host/render/scene_object.h) in the hand's own frame (a left
  // hand's: mirrored), or null when the run has none.
  const SceneObject* object = nullptr;
  // The second hand, or null when the run has one hand.
  const SecondHandView* second = nullptr;
};

// What the sinks wrote for one pose, in sink order; the manifest sink lists it.
struct PoseFiles {
  struct File {
    std::string key;  // e.g. "mesh", "controlnet"
    std::string path; // relative to the output directory
    bool per_pose;    // false: a batch file shared by every pose (listed, not counted per pose)
  };
  std::vector<File> files;
  std::vector<std::string> view_files; // per rasterized view: its map file, or ""
  // Per rasterized view, further files under their own keys (e.g. "depth_png16").
  std::vector<std::vector<std::pair<std::string, std::string>>> view_extra;
  std::vector<std::pair<std::string, std::string>> fields; // extra record fields: key, JSON

  void add(std::string key, std::string path, bool per_pose = true) {
    files.push_back({std::move(key), std::move(path), per_pose});
  }
  void addViewFile(size_t view, std::string path) {
    if (view_files.size() <= view) view_files.resize(view + 1);
    view_files[view] = std::move(path);
  }
  void addViewFile(size_t view, std::string key, std::string path) {
    if (view_extra.size() <= view) view_extra.resize(view + 1);
    view_extra[view].emplace_back(std::move(key), std::move(path));
  }
};

// One chunk of consecutive poses, all written by every sink's writePose.
struct ChunkResult {
  size_t first = 0, count = 0; // global index of the first pose; poses in the chunk
  const float* positions;      // count x V x 3
  const float* normals;        // count x V x 3
};

// The files a sink writes in a run, named for the run record (host/job/run_dir.h), so that
// --overwrite and the cleaning of temporaries touch exactly them and nothing else in the
// directory. Per-pose files are patterns relative to the output directory in which "{pose}"
// stands for the pose's stem (PoseResult::name); batch files are names relative to it.
struct RunFileList {
  std::vector<std::string> per_pose;
  std::vector<std::string> batch;
  std::vector<std::string> view_keys; // keys of a view's manifest record that name its files
};

// One complete shard of a run, whose outputs a merge joins into the whole run's.
struct ShardOutput {
  std::string dir;           // the shard's directory
  RunNames names;            // its files' names (its suffix)
  size_t first = 0;          // global index of its first pose
  size_t poses = 0;          // its complete poses
  size_t manifest_bytes = 0; // the bytes of their records at the start of its manifest
};

// Files and bytes a sink wrote outside writePose (batch files), for the run's summary.
struct SinkTotals {
  size_t files = 0;
  unsigned long long bytes = 0;
  void addFile(const std::string& path); // counts the file and its size
};

class OutputSink {
public:
  virtual ~OutputSink() = default;

  virtual ViewNeed views() const { return ViewNeed::kNone; }
  // Whether writePose reads PoseResult::penetration (the pipeline measures it only then).
  virtual bool wantsPenetration() const { return false; }
  // Every file this sink would write in `run` (its names, hand and view_names are set), into
  // `out`: per-pose patterns for each view name the sink writes, batch files under run.names.
  virtual void listFiles(const RunContext& run, RunFileList& out) const {
    (void)run;
    (void)out;
  }
  // Merging the shards of a run (`handsynth merge`, host/job/merge.h), in shard order: the
  // merge moves the per-pose files (the manifests list them); each sink joins its own batch
  // files. checkShards, before anything moves: throws hs::Error naming a shard's file that
  // cannot be merged (missing, truncated); mergeShards: writes the whole run's batch files
  // into out_dir (every shard's per-pose files already there) and appends the path of each
  // file it committed to `written`.
  virtual void checkShards(const std::vector<ShardOutput>& shards) const { (void)shards; }
  virtual void mergeShards(const std::vector<ShardOutput>& shards, const std::string& out_dir,
                           std::vector<std::string>& written) const {
    (void)shards;
    (void)out_dir;
    (void)written;
  }
  // Before the first pose (after every input was checked): directories, streamed files.
  virtual void begin(const RunContext& run) { (void)run; }
  // One pose; called from many threads at once for different poses. Per-pose files are written
  // atomically (temporary + rename) and listed in `files`.
  virtual void writePose(const PoseResult& pose, PoseFiles& files) = 0;
  // After every pose of the chunk was written by every sink: serial, in pose order. Streamed
  // outputs append here; `files` holds each pose's PoseFiles.
  virtual void appendChunk(const ChunkResult& chunk, const std::vector<PoseFiles>& files) {
    (void)chunk;
    (void)files;
  }
  // After the last chunk, and also when the run stops on an error (then best effort: what is
  // complete stays readable). Batch files count themselves in `totals`.
  virtual void finish(SinkTotals& totals) { (void)totals; }
};

} // namespace hs
