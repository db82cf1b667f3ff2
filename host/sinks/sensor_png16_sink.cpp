// The sensor's depth as 16-bit PNG: maps/<index>_<camera>_sensor.png per rasterized view, when
// the run has a sensor model (host/sensor/sensor.h): millimetres (kPng16DepthScaleMm per unit),
// rounded, 0 = invalid (the sensor's holes, shadows, range and the background).
#include "host/io/png.h"
#include "host/sinks/sinks.h"
#include "host/util/file_util.h"

namespace hs {

namespace {

std::string sensorFile(const std::string& stem, const std::string& view) {
  return "maps/" + stem + "_" + view + "_sensor.png";
}

class SensorPng16Sink final : public OutputSink {
public:
  ViewNeed views() const override { return ViewNeed::kAll; }
  void listFiles(const RunContext& run, RunFileList& out) const override {
    for (const std::string& view : run.view_names)
      out.per_pose.push_back(sensorFile("{pose}", view));
    out.view_keys.push_back("depth_sensor_png16");
  }
  void begin(const RunContext& run) override {
    run_ = run;
    makeDirectories(run.out_dir + "/maps");
  }
  void writePose(const PoseResult& pose, PoseFiles& files) override {
    Gray16Image image;
    for (size_t v = 0; v < pose.views.size(); ++v) {
      const std::vector<float>* depth = pose.views[v].sensor;
      if (!depth) continue; // no sensor stage ran (cannot happen in a run that has this sink)
      image.width = pose.views[v].maps->width;
      image.height = pose.views[v].maps->height;
      image.pixels.resize(depth->size());
      for (size_t p = 0; p < depth->size(); ++p) image.pixels[p] = depthUnits((*depth)[p]);
      const std::string rel = sensorFile(pose.name, pose.views[v].camera->name);
      writePng16(run_.out_dir + "/" + rel, image);
      files.addViewFile(v, "depth_sensor_png16", rel);
    }
  }

private:
  RunContext run_;
};

} // namespace

std::unique_ptr<OutputSink> makeSensorPng16Sink() {
  return std::make_unique<SensorPng16Sink>();
}

} // namespace hs
