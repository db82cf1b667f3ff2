// The EXR outputs (host/io/exr_io.h): maps/<index>_<camera>.exr per rasterized view,
// maps/<index>_<camera>_depth.exr (the depth alone, channel Y, for general image readers) and
// geometry/<index>.exr, the mesh as a geometry image.
#include "host/io/exr_io.h"
#include "host/sinks/sinks.h"
#include "host/util/file_util.h"

#include <string>
#include <utility>

namespace hs {

namespace {

// The file of a pose's geometry image ({pose} patterns: the stem).
std::string geometryFile(const std::string& stem) {
  return "geometry/" + stem + ".exr";
}

ExrPoseInfo poseInfo(const PoseResult& pose, const RunContext& run) {
  return ExrPoseInfo{pose.index, pose.id, run.profile->name, ""};
}

// One EXR file per rasterized view of a pose, maps/<index>_<camera><suffix>.exr, listed under
// the view's `key` ("file": the view's map file, which the manifest names first).
class ViewExrSink : public OutputSink {
public:
  ViewExrSink(std::string suffix, std::string key)
      : suffix_(std::move(suffix)), key_(std::move(key)) {}

  ViewNeed views() const override { return ViewNeed::kAll; }
  void listFiles(const RunContext& run, RunFileList& out) const override {
    for (const std::string& view : run.view_names) out.per_pose.push_back(file("{pose}", view));
    out.view_keys.push_back(key_); // the manifest sink's key of a view's file
  }
  void begin(const RunContext& run) override {
    run_ = run;
    makeDirectories(run.out_dir + "/maps");
  }
  void writePose(const PoseResult& pose, PoseFiles& files) override {
    ExrPoseInfo info = poseInfo(pose, run_);
    for (size_t v = 0; v < pose.views.size(); ++v) {
      const Camera& cam = *pose.views[v].camera;
      const std::string rel = file(pose.name, cam.name);
      info.view = cam.name;
      writeView(run_.out_dir + "/" + rel, pose.views[v], info);
      if (key_ == "file")
        files.addViewFile(v, rel);
      else
        files.addViewFile(v, key_, rel);
    }
  }

protected:
  virtual void writeView(const std::string& path, const PoseView& view,
                         const ExrPoseInfo& info) = 0;

private:
  std::string file(const std::string& stem, const std::string& view) const {
    return "maps/" + stem + "_" + view + suffix_ + ".exr";
  }

  std::string suffix_, key_;
  RunContext run_;
};

class ExrMapsSink final : public ViewExrSink {
public:
  ExrMapsSink(ExrCodec codec, bool float_normals, int zip_level)
      : ViewExrSink("", "file"), codec_(codec), float_normals_(float_normals),
        zip_level_(zip_level) {}

private:
  void writeView(const std::string& path, const PoseView& view, const ExrPoseInfo& info) override {
    writeMapsExr(path, *view.maps, *view.camera, info, codec_, float_normals_, zip_level_,
                 view.sensor ? view.sensor->data() : nullptr,
                 view.amodal_part ? view.amodal_part->data() : nullptr);
  }

  ExrCodec codec_;
  bool float_normals_;
  int zip_level_;
};

class DepthExrSink final : public ViewExrSink {
public:
  DepthExrSink(ExrCodec codec, int zip_level)
      : ViewExrSink("_depth", "depth_exr"), codec_(codec), zip_level_(zip_level) {}

private:
  void writeView(const std::string& path, const PoseView& view, const ExrPoseInfo& info) override {
    writeDepthExr(path, *view.maps, *view.camera, info, codec_, zip_level_);
  }

  ExrCodec codec_;
  int zip_level_;
};

class GeometryImageSink final : public OutputSink {
public:
  GeometryImageSink(ExrCodec codec, int zip_level) : codec_(codec), zip_level_(zip_level) {}

  void listFiles(const RunContext&, RunFileList& out) const override {
    out.per_pose.push_back(geometryFile("{pose}"));
  }
  void begin(const RunContext& run) override {
    run_ = run;
    makeDirectories(run.out_dir + "/geometry");
  }
  void writePose(const PoseResult& pose, PoseFiles& files) override {
    const std::string rel = geometryFile(pose.name);
    writeGeometryImageExr(run_.out_dir + "/" + rel, *run_.topo, pose.mesh.positions,
                          pose.mesh.normals, poseInfo(pose, run_), codec_, zip_level_);
    files.add("geometry_image", rel);
  }

private:
  ExrCodec codec_;
  int zip_level_;
  RunContext run_;
};

} // namespace

std::unique_ptr<OutputSink> makeExrMapsSink(ExrCodec codec, bool float_normals, int zip_level) {
  return std::make_unique<ExrMapsSink>(codec, float_normals, zip_level);
}

std::unique_ptr<OutputSink> makeDepthExrSink(ExrCodec codec, int zip_level) {
  return std::make_unique<DepthExrSink>(codec, zip_level);
}

std::unique_ptr<OutputSink> makeGeometryImageSink(ExrCodec codec, int zip_level) {
  return std::make_unique<GeometryImageSink>(codec, zip_level);
}

} // namespace hs
