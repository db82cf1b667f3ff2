// previews/<index>.png (the first camera's view, host/render/preview.h) and, for the first
// poses, previews/contact_sheet.png; with keypoints, previews/<index>_<camera>_keypoints.png
// for every view, its 2-D keypoints and skeleton drawn (listed per view as
// "preview_keypoints"). The plain first-view preview stays what `merge` builds the contact
// sheet from.
#include "host/io/png.h"
#include "host/render/preview.h"
#include "host/sinks/pose_annotations.h"
#include "host/sinks/sinks.h"
#include "host/util/file_util.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <mutex>

namespace hs {

namespace {

constexpr int kSheetColumns = 4; // of the contact sheet

std::string previewFile(const std::string& stem) {
  return "previews/" + stem + ".png";
}
std::string keypointsFile(const std::string& stem, const std::string& view) {
  return "previews/" + stem + "_" + view + "_keypoints.png";
}

class PreviewSink final : public OutputSink {
public:
  PreviewSink(size_t sheet_poses, bool first_view, bool keypoints)
      : sheet_poses_(sheet_poses), first_view_(first_view), keypoints_(keypoints) {}

  ViewNeed views() const override { return keypoints_ ? ViewNeed::kAll : ViewNeed::kFirst; }
  void listFiles(const RunContext& run, RunFileList& out) const override {
    if (run.view_names.empty()) return;
    if (keypoints_) {
      for (const std::string& view : run.view_names)
        out.per_pose.push_back(keypointsFile("{pose}", view));
      out.view_keys.push_back("preview_keypoints");
    }
    if (!first_view_) return;
    out.per_pose.push_back(previewFile("{pose}"));
    out.batch.push_back(run.names.contactSheet());
  }
  void begin(const RunContext& run) override {
    out_dir_ = run.out_dir;
    first_index_ = run.first_index;
    sheet_name_ = run.names.contactSheet();
    makeDirectories(out_dir_ + "/previews");
    // A shard's sheet holds the run's first poses only if it has them (`merge` draws the
    // run's); a resumed run reads back the previews of the poses already listed.
    for (size_t i = 0; first_view_ && i < run.resume_poses; ++i) {
      const size_t index = run.shard_first + i;
      if (index - run.first_index >= sheet_poses_) break;
      done_.push_back(readPng(out_dir_ + "/" + previewFile(poseStem(index))));
    }
  }
  void writePose(const PoseResult& pose, PoseFiles& files) override {
    if (pose.views.empty()) return;
    if (keypoints_) {
      const PoseKeypoints keypoints = poseKeypoints(pose);
      for (size_t v = 0; v < pose.views.size(); ++v) {
        Rgb8Image img = previewImage(*pose.views[v].maps, pose.views[v].sensor);
        drawKeypoints(img, viewKeypoints(keypoints, pose, v));
        const std::string rel = keypointsFile(pose.name, pose.views[v].camera->name);
        writePng(out_dir_ + "/" + rel, img);
        files.addViewFile(v, "preview_keypoints", rel);
      }
    }
    if (!first_view_) return;
    Rgb8Image img = previewImage(*pose.views[0].maps, pose.views[0].sensor);
    const std::string rel = previewFile(pose.name);
    writePng(out_dir_ + "/" + rel, img);
    files.add("preview", rel);
    if (pose.index - first_index_ < sheet_poses_) { // the run's first poses (a range too)
      std::lock_guard<std::mutex> lock(mutex_);
      sheet_[pose.index] = std::move(img);
    }
  }
  void appendChunk(const ChunkResult& chunk, const std::vector<PoseFiles>&) override {
    // Only poses whose chunk is complete go on the sheet (a stopped run shows what is listed).
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = sheet_.lower_bound(chunk.first);
         it != sheet_.end() && it->first < chunk.first + chunk.count;) {
      done_.push_back(std::move(it->second));
      it = sheet_.erase(it);
    }
  }
  void mergeShards(const std::vector<ShardOutput>& shards, const std::string& out_dir,
                   std::vector<std::string>& written) const override {
    // The whole run's sheet: its first poses' previews (a pose without a view has none).
    if (!first_view_ || shards.empty()) return;
    size_t poses = 0;
    for (const ShardOutput& s : shards) poses += s.poses;
    std::vector<Rgb8Image> images;
    for (size_t i = 0; i < std::min(sheet_poses_, poses); ++i) {
      const std::string path = out_dir + "/" + previewFile(poseStem(shards[0].first + i));
      if (fileSizeOrZero(path) == 0) break;
      images.push_back(readPng(path));
    }
    if (images.empty()) return;
    const std::string path = out_dir + "/" + RunNames().contactSheet();
    writePng(path, contactSheet(images, kSheetColumns));
    written.push_back(path);
  }
  void finish(SinkTotals& totals) override {
    if (done_.empty()) return;
    const std::string path = out_dir_ + "/" + sheet_name_;
    writePng(path, contactSheet(done_, kSheetColumns));
    totals.addFile(path);
  }

private:
  size_t sheet_poses_;
  bool first_view_, keypoints_; // previews/<index>.png and the sheet; the keypoint previews
  size_t first_index_ = 0;
  std::string out_dir_, sheet_name_;
  std::mutex mutex_;
  std::map<size_t, Rgb8Image> sheet_; // written, chunk not yet complete
  std::vector<Rgb8Image> done_;       // in pose order
};

} // namespace

std::unique_ptr<OutputSink> makePreviewSink(size_t contact_sheet_poses, bool first_view,
                                            bool keypoints) {
  return std::make_unique<PreviewSink>(contact_sheet_poses, first_view, keypoints);
}

} // namespace hs
