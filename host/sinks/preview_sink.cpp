// previews/<index>.png (the first camera's view, host/render/preview.h) and, for the first
// poses, previews/contact_sheet.png.
#include "host/io/png.h"
#include "host/render/preview.h"
#include "host/sinks/sinks.h"
#include "host/util/file_util.h"

#include <cstdio>
#include <map>
#include <mutex>

namespace hs {

namespace {

std::string previewFile(const std::string& stem) {
  return "previews/" + stem + ".png";
}

class PreviewSink final : public OutputSink {
public:
  explicit PreviewSink(size_t sheet_poses) : sheet_poses_(sheet_poses) {}

  ViewNeed views() const override { return ViewNeed::kFirst; }
  void listFiles(const RunContext& run, RunFileList& out) const override {
    if (run.view_names.empty()) return;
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
    for (size_t i = 0; i < run.resume_poses; ++i) {
      const size_t index = run.shard_first + i;
      if (index - run.first_index >= sheet_poses_) break;
      char name[32];
      std::snprintf(name, sizeof name, "%06zu", index);
      done_.push_back(readPng(out_dir_ + "/previews/" + name + ".png"));
    }
  }
  void writePose(const PoseResult& pose, PoseFiles& files) override {
    if (pose.views.empty()) return;
    Rgb8Image img = previewImage(*pose.views[0].maps);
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
  void finish(SinkTotals& totals) override {
    if (done_.empty()) return;
    const std::string path = out_dir_ + "/" + sheet_name_;
    writePng(path, contactSheet(done_, 4));
    totals.addFile(path);
  }

private:
  size_t sheet_poses_;
  size_t first_index_ = 0;
  std::string out_dir_, sheet_name_;
  std::mutex mutex_;
  std::map<size_t, Rgb8Image> sheet_; // written, chunk not yet complete
  std::vector<Rgb8Image> done_;       // in pose order
};

} // namespace

std::unique_ptr<OutputSink> makePreviewSink(size_t contact_sheet_poses) {
  return std::make_unique<PreviewSink>(contact_sheet_poses);
}

} // namespace hs
