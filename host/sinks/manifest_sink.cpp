// manifest.jsonl: one JSON record per pose, in pose order (docs/conventions.md "Outputs"): the
// pose, the files every other sink wrote for it, its keypoints in hand space and per view, and how
// deep one body of the hand reaches into another (host/render/penetration.h).
//
// Durable: records are appended per completed chunk (every file of every pose in it is
// complete by then), in one write each, under the final name; after any stop, a crash
// included, its complete lines list exactly poses whose files are complete. A kill in the
// middle of that write can leave a torn last line (no '\n'): not a record, readers drop it.
#include "host/model/dofs.h"
#include "host/model/layout.h"
#include "host/model/shape.h"
#include "host/render/keypoints.h"
#include "host/render/penetration.h"
#include "host/sinks/pose_annotations.h"
#include "host/sinks/sinks.h"
#include "host/util/file_util.h"
#include "host/util/json_text.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

namespace hs {

namespace {

void appendCamera(std::string& out, const Camera& cam) {
  out += "{\"name\":";
  appendJsonString(out, cam.name);
  const std::pair<const char*, double> intrinsics[] = {
      {"fx", cam.fx}, {"fy", cam.fy}, {"cx", cam.cx}, {"cy", cam.cy}};
  for (const auto& [key, value] : intrinsics) {
    out += ',';
    appendKey(out, key);
    appendDouble(out, value);
  }
  out += ",\"width\":" + std::to_string(cam.width) + ",\"height\":" + std::to_string(cam.height);
  out += ",\"camera_from_hand\":[";
  for (size_t i = 0; i < cam.camera_from_hand.size(); ++i) {
    if (i) out += ',';
    appendDouble(out, cam.camera_from_hand[i]);
  }
  out += "]}";
}

// A view's record; with a second hand (`second` not null) its keypoints follow the first's (42:
// right 21 then left 21) and its box is bbox_left.
void appendView(std::string& out, const PoseView& view, const std::string& file,
                const std::vector<std::pair<std::string, std::string>>& extra,
                const ViewKeypoints& first, const JointOrder& order,
                const ViewKeypoints* second = nullptr) {
  const Camera& cam = *view.camera;
  out += "{\"camera\":";
  appendCamera(out, cam);
  if (!file.empty()) {
    out += ",\"file\":";
    appendJsonString(out, file);
  }
  for (const auto& [key, path] : extra) {
    out += ',';
    appendKey(out, key.c_str());
    appendJsonString(out, path);
  }
  auto appendBox = [&](const char* key, uint32_t part_offset) {
    std::array<int, 4> box;
    out += key;
    if (!handBox(*view.maps, box, part_offset))
      out += "null";
    else
      out += "[" + std::to_string(box[0]) + "," + std::to_string(box[1]) + "," +
             std::to_string(box[2]) + "," + std::to_string(box[3]) + "]";
  };
  appendBox(",\"bbox\":", 0);
  if (second) appendBox(",\"bbox_left\":", kSecondHandPartOffset);
  const ViewKeypoints* hands[2] = {&first, second};
  const int count = second ? 2 : 1;
  out += ",\"keypoints_camera\":[";
  for (int h = 0; h < count; ++h)
    for (int j = 0; j < HS_NUM_JOINTS; ++j) {
      if (h || j) out += ',';
      out += '[';
      for (size_t c = 0; c < 3; ++c) {
        if (c) out += ',';
        appendDouble(out, hands[h]->camera[size_t(order[size_t(j)])][c]);
      }
      out += ']';
    }
  out += "],\"keypoints_2d\":[";
  for (int h = 0; h < count; ++h)
    for (int j = 0; j < HS_NUM_JOINTS; ++j) {
      if (h || j) out += ',';
      const ViewKeypoints& k = *hands[h];
      if (k.in_front[size_t(order[size_t(j)])]) {
        out += '[';
        appendDouble(out, k.pixel[size_t(order[size_t(j)])][0]);
        out += ',';
        appendDouble(out, k.pixel[size_t(order[size_t(j)])][1]);
        out += ']';
      } else {
        out += "null";
      }
    }
  out += "],\"visible\":[";
  for (int h = 0; h < count; ++h)
    for (int j = 0; j < HS_NUM_JOINTS; ++j) {
      if (h || j) out += ',';
      out += hands[h]->visible[size_t(order[size_t(j)])] ? "true" : "false";
    }
  out += ']';
  if (view.background) { // the plane n . p = offset_mm in camera space
    out += ",\"background\":{\"kind\":";
    appendJsonString(out, backgroundNames()[size_t(view.background->kind)]);
    out += ",\"normal\":[";
    for (int c = 0; c < 3; ++c) {
      if (c) out += ',';
      appendDouble(out, view.background->normal[c]);
    }
    out += "],\"offset_mm\":";
    appendDouble(out, view.background->offset_mm);
    out += '}';
  }
  out += '}';
}

// "penetration_mm": depth rounded to 0.01 mm, "penetration_bodies": [inner, outer] or [] and
// "penetration_parts" the same for their parts.
void appendPenetration(std::string& out, const Penetration& p) {
  char depth[32];
  std::snprintf(depth, sizeof depth, "%.2f", p.depth_mm);
  out += ",\"penetration_mm\":";
  out += depth;
  out += ",\"penetration_bodies\":[";
  if (p.inner >= 0) {
    appendJsonString(out, penetrationBodyName(p.inner));
    out += ',';
    appendJsonString(out, penetrationBodyName(p.outer));
  }
  out += "],\"penetration_parts\":[";
  if (p.inner_part >= 0) {
    appendJsonString(out, penetrationPartName(p.inner_part));
    out += ',';
    appendJsonString(out, penetrationPartName(p.outer_part));
  }
  out += ']';
}

// "object": kind, placement, size_mm, centre_mm, rotation (object -> hand, row-major; its axis
// is its z) and clearance_mm, in the hand's own frame.
void appendObject(std::string& out, const SceneObject& o) {
  out += ",\"object\":{\"kind\":";
  appendJsonString(out, objectKindNames()[size_t(o.kind)]);
  out += ",\"placement\":";
  appendJsonString(out, objectPlacementNames()[size_t(o.placement)]);
  const int sizes = o.kind == ObjectKind::kSphere ? 1 : o.kind == ObjectKind::kBox ? 3 : 2;
  auto list = [&](const char* key, const double* v, int n) {
    out += ",\"";
    out += key;
    out += "\":[";
    for (int k = 0; k < n; ++k) {
      if (k) out += ',';
      appendDouble(out, v[k]);
    }
    out += ']';
  };
  list("size_mm", o.size, sizes);
  list("centre_mm", o.centre, 3);
  list("rotation", o.rotation, 9);
  out += ",\"clearance_mm\":";
  appendDouble(out, o.clearance_mm);
  if (o.grasp) {
    // Per chain, thumb .. little: the nearest vertex, its gap and whether it touches.
    out += ",\"contacts\":[";
    for (int c = 0; c < 5; ++c) {
      if (c) out += ',';
      out += "{\"point_mm\":[";
      for (int x = 0; x < 3; ++x) {
        if (x) out += ',';
        appendDouble(out, o.contact[c][x]);
      }
      out += "],\"gap_mm\":";
      appendDouble(out, o.gap_mm[c]);
      out += o.touching[c] ? ",\"touching\":true}" : ",\"touching\":false}";
    }
    out += ']';
  }
  out += '}';
}

class ManifestSink final : public OutputSink {
public:
  // Every view's camera, keypoints, visibility (against its depth map) and box are recorded
  // whatever else is written: a keypoints-only data set (no map files) has them too.
  ViewNeed views() const override { return ViewNeed::kAll; }
  bool wantsPenetration() const override { return true; }
  void mergeShards(const std::vector<ShardOutput>& shards, const std::string& out_dir,
                   std::vector<std::string>& written) const override {
    // The shards' complete records in order (each record already holds its global index and
    // merged npy_row).
    AtomicFile merged(out_dir + "/" + RunNames().manifest(), /*sync=*/true);
    for (const ShardOutput& s : shards)
      copyFileBytes(s.dir + "/" + s.names.manifest(), 0, s.manifest_bytes, merged);
    merged.commit();
    written.push_back(merged.path());
  }
  void begin(const RunContext& run) override {
    run_ = run;
    order_ = jointOrder(run.joint_order);
    const std::string path = run.out_dir + "/" + run.names.manifest();
    file_ = run.resume_poses > 0 ? std::make_unique<AppendFile>(path, run.resume_manifest_bytes)
                                 : std::make_unique<AppendFile>(path);
    path_ = file_->path();
  }

  void writePose(const PoseResult& pose, PoseFiles& files) override {
    std::string rec;
    rec.reserve(4096);
    rec += "{\"index\":" + std::to_string(pose.index) + ",\"id\":";
    appendJsonString(rec, pose.id);
    rec += ",\"dofs\":{";
    for (int d = 0; d < kNumDofs; ++d) {
      if (d) rec += ',';
      appendKey(rec, dofTable()[d].name);
      appendFloat(rec, pose.dofs_file[d]);
    }
    rec += '}';
    if (run_.times) {
      rec += ",\"time_s\":";
      appendDouble(rec, pose.time_s);
    }
    if (run_.shapes) {
      // The hand-shape factors (host/model/shape.h) by name without the "shape_" prefix.
      rec += ",\"shape\":{";
      for (int k = 0; k < kShapeDims; ++k) {
        if (k) rec += ',';
        appendKey(rec, shapeTable()[size_t(k)].name + 6);
        appendFloat(rec, pose.shape ? pose.shape[k] : 1.0f);
      }
      rec += '}';
    }
    if (pose.source_fields) rec += *pose.source_fields;
    rec += ",\"files\":{";
    for (size_t f = 0; f < files.files.size(); ++f) {
      if (f) rec += ',';
      appendKey(rec, files.files[f].key.c_str());
      appendJsonString(rec, files.files[f].path);
    }
    const PoseKeypoints keypoints = poseKeypoints(pose); // and every view's margins
    PoseKeypoints second_keypoints{};
    if (pose.second) second_keypoints = secondHandKeypoints(*pose.second);
    rec += "},\"keypoints_hand\":[";
    for (int j = 0; j < HS_NUM_JOINTS; ++j) {
      if (j) rec += ',';
      appendFloats(rec, keypoints.hand + order_[size_t(j)] * 3, 3);
    }
    if (pose.second)
      for (int j = 0; j < HS_NUM_JOINTS; ++j) {
        rec += ',';
        appendFloats(rec, second_keypoints.hand + order_[size_t(j)] * 3, 3);
      }
    rec += ']';
    if (!pose.penetration) throw std::logic_error("manifest: the pipeline measured no penetration");
    appendPenetration(rec, *pose.penetration);
    if (pose.object) appendObject(rec, *pose.object);
    if (pose.second) {
      // The second hand: a left hand, the mirror image of the right hand its dofs pose.
      const SecondHandView& s = *pose.second;
      rec += ",\"second_hand\":{\"side\":\"left\",\"arrangement\":";
      appendJsonString(rec, s.arrangement);
      rec += ",\"dofs\":{";
      for (int d = 0; d < kNumDofs; ++d) {
        if (d) rec += ',';
        appendKey(rec, dofTable()[d].name);
        appendFloat(rec, s.dofs_file[d]);
      }
      rec += "},\"draws\":" + std::to_string(s.attempts) + ",\"penetration_mm\":";
      char depth[32];
      std::snprintf(depth, sizeof depth, "%.2f", s.penetration_mm);
      rec += depth;
      if (s.unresolved) rec += ",\"unresolved\":true";
      rec += '}';
    }
    if (run_.hand != HandSide::kRight)
      rec += pose.left ? ",\"side\":\"left\"" : ",\"side\":\"right\"";
    if (!pose.views.empty()) {
      rec += ",\"views\":[";
      for (size_t v = 0; v < pose.views.size(); ++v) {
        if (v) rec += ',';
        const std::string& file = v < files.view_files.size() ? files.view_files[v] : kNoFile;
        const ViewKeypoints first = viewKeypoints(keypoints, pose, v);
        ViewKeypoints second{};
        if (pose.second) second = viewKeypoints(second_keypoints, *pose.second->rig, pose.views[v]);
        appendView(rec, pose.views[v], file,
                   v < files.view_extra.size() ? files.view_extra[v] : kNoExtra, first, order_,
                   pose.second ? &second : nullptr);
      }
      rec += ']';
    }
    for (const auto& [key, json] : files.fields) {
      rec += ',';
      appendKey(rec, key.c_str());
      rec += json;
    }
    rec += "}\n";
    std::lock_guard<std::mutex> lock(mutex_);
    pending_[pose.index] = std::move(rec);
  }

  void appendChunk(const ChunkResult& chunk, const std::vector<PoseFiles>&) override {
    std::string lines;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (size_t i = chunk.first; i < chunk.first + chunk.count; ++i) {
        auto it = pending_.find(i);
        if (it == pending_.end())
          throw std::logic_error("manifest: pose " + std::to_string(i) + " was not written");
        lines += it->second;
        pending_.erase(it);
      }
    }
    file_->append(lines); // one write; only a kill during it can leave a torn last line
  }

  void finish(SinkTotals& totals) override {
    if (!file_) return;
    file_->close();
    totals.addFile(path_);
  }

private:
  static inline const std::string kNoFile;
  static inline const std::vector<std::pair<std::string, std::string>> kNoExtra;
  RunContext run_;
  JointOrder order_{}; // of the written keypoints
  std::unique_ptr<AppendFile> file_;
  std::string path_;
  std::mutex mutex_;
  std::map<size_t, std::string> pending_; // written poses whose chunk is not yet complete
};

} // namespace

std::unique_ptr<OutputSink> makeManifestSink() {
  return std::make_unique<ManifestSink>();
}

} // namespace hs
