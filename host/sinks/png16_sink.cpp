// Depth as 16-bit PNG: maps/<index>_<camera>_depth.png per rasterized view, the
// format of most real-sensor data sets. One unit = kPng16DepthScaleMm millimetres of z-depth
// along the optical axis (the EXR's Z), rounded to the nearest unit; 0 = background (and depths
// beyond 65,535 units, which sensors also report as no measurement).
#include "host/io/png.h"
#include "host/sinks/sinks.h"
#include "host/util/file_util.h"
#include "host/util/json_text.h"

#include <cmath>

namespace hs {

namespace {

std::string depthFile(const std::string& stem, const std::string& view) {
  return "maps/" + stem + "_" + view + "_depth.png";
}

class DepthPng16Sink final : public OutputSink {
public:
  ViewNeed views() const override { return ViewNeed::kAll; }
  void listFiles(const RunContext& run, RunFileList& out) const override {
    for (const std::string& view : run.view_names)
      out.per_pose.push_back(depthFile("{pose}", view));
    out.view_keys.push_back("depth_png16");
  }
  void begin(const RunContext& run) override {
    run_ = run;
    makeDirectories(run.out_dir + "/maps");
  }
  void writePose(const PoseResult& pose, PoseFiles& files) override {
    if (!pose.views.empty()) {
      std::string scale;
      appendDouble(scale, kPng16DepthScaleMm);
      files.fields.emplace_back("depth_png16_scale_mm", scale);
    }
    Gray16Image image;
    for (size_t v = 0; v < pose.views.size(); ++v) {
      const RasterMaps& maps = *pose.views[v].maps;
      image.width = maps.width;
      image.height = maps.height;
      image.pixels.resize(maps.depth.size());
      for (size_t p = 0; p < maps.depth.size(); ++p) image.pixels[p] = depthUnits(maps.depth[p]);
      const std::string rel = depthFile(pose.name, pose.views[v].camera->name);
      writePng16(run_.out_dir + "/" + rel, image);
      files.addViewFile(v, "depth_png16", rel);
    }
  }

private:
  RunContext run_;
};

} // namespace

uint16_t depthUnits(float depth_mm) {
  if (!std::isfinite(depth_mm) || depth_mm <= 0) return 0;
  const double units = std::nearbyint(double(depth_mm) / kPng16DepthScaleMm);
  if (units > 65535.0) return 0;
  return uint16_t(units < 1.0 ? 1.0 : units);
}

std::unique_ptr<OutputSink> makeDepthPng16Sink() {
  return std::make_unique<DepthPng16Sink>();
}

} // namespace hs
