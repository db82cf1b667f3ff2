// Depth as 16-bit PNG, the format of most real-sensor data sets, one file per rasterized view:
//   maps/<index>_<camera>_depth.png: the clean depth. One unit = kPng16DepthScaleMm millimetres
//     of z-depth along the optical axis (the EXR's Z), rounded to the nearest unit; 0 =
//     background (and depths beyond 65,535 units, which sensors also report as no measurement).
//   maps/<index>_<camera>_sensor.png: the sensor's depth, when the run has a sensor model
//     (host/sensor/sensor.h), in the same units; 0 = invalid (the sensor's holes, shadows, range
//     and the background).
#include "host/io/png.h"
#include "host/sinks/sinks.h"
#include "host/util/file_util.h"
#include "host/util/json_text.h"

#include <cmath>

namespace hs {

namespace {

// Which depth a sink writes, under which name and view-record key.
struct Png16Depth {
  const char* suffix; // of the file name
  const char* key;    // of the view record
  bool sensor;        // the sensor's depth, else the clean depth
};
constexpr Png16Depth kCleanDepth{"_depth.png", "depth_png16", false};
constexpr Png16Depth kSensorDepth{"_sensor.png", "depth_sensor_png16", true};

class DepthPng16Sink final : public OutputSink {
public:
  explicit DepthPng16Sink(const Png16Depth& what) : what_(what) {}
  ViewNeed views() const override { return ViewNeed::kAll; }
  void listFiles(const RunContext& run, RunFileList& out) const override {
    for (const std::string& view : run.view_names) out.per_pose.push_back(file("{pose}", view));
    out.view_keys.push_back(what_.key);
  }
  void begin(const RunContext& run) override {
    run_ = run;
    makeDirectories(run.out_dir + "/maps");
  }
  void writePose(const PoseResult& pose, PoseFiles& files) override {
    if (!what_.sensor && !pose.views.empty()) { // the scale, once per record
      std::string scale;
      appendDouble(scale, kPng16DepthScaleMm);
      files.fields.emplace_back("depth_png16_scale_mm", scale);
    }
    Gray16Image image;
    for (size_t v = 0; v < pose.views.size(); ++v) {
      const PoseView& view = pose.views[v];
      const std::vector<float>* depth = what_.sensor ? view.sensor : &view.maps->depth;
      if (!depth) continue; // no sensor stage ran (cannot happen in a run that has this sink)
      image.width = view.maps->width;
      image.height = view.maps->height;
      image.pixels.resize(depth->size());
      for (size_t p = 0; p < depth->size(); ++p) image.pixels[p] = depthUnits((*depth)[p]);
      const std::string rel = file(pose.name, view.camera->name);
      writePng16(run_.out_dir + "/" + rel, image);
      files.addViewFile(v, what_.key, rel);
    }
  }

private:
  std::string file(const std::string& stem, const std::string& view) const {
    return "maps/" + stem + "_" + view + what_.suffix;
  }
  Png16Depth what_;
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
  return std::make_unique<DepthPng16Sink>(kCleanDepth);
}

std::unique_ptr<OutputSink> makeSensorPng16Sink() {
  return std::make_unique<DepthPng16Sink>(kSensorDepth);
}

} // namespace hs
