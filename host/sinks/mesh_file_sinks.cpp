// meshes/<index>.ply and meshes/<index>.obj: one mesh file per pose (host/io/mesh_io.h).
#include "host/io/mesh_io.h"
#include "host/sinks/sinks.h"
#include "host/util/file_util.h"

namespace hs {

namespace {

class MeshFileSink final : public OutputSink {
public:
  using Writer = void (*)(const std::string&, const MeshView&);
  MeshFileSink(const char* extension, Writer writer) : extension_(extension), writer_(writer) {}

  void listFiles(const RunContext&, RunFileList& out) const override {
    out.per_pose.push_back(fileOf("{pose}"));
  }
  void begin(const RunContext& run) override {
    out_dir_ = run.out_dir;
    makeDirectories(out_dir_ + "/meshes");
  }
  void writePose(const PoseResult& pose, PoseFiles& files) override {
    const std::string rel = fileOf(pose.name);
    writer_(out_dir_ + "/" + rel, pose.mesh);
    files.add("mesh", rel);
  }

private:
  std::string fileOf(const std::string& stem) const { return "meshes/" + stem + extension_; }

  const char* extension_;
  Writer writer_;
  std::string out_dir_;
};

} // namespace

std::unique_ptr<OutputSink> makePlySink() {
  return std::make_unique<MeshFileSink>(".ply", writePly);
}

std::unique_ptr<OutputSink> makeObjSink() {
  return std::make_unique<MeshFileSink>(".obj", writeObj);
}

} // namespace hs
