// meshes/<index>.ply and meshes/<index>.obj: one mesh file per pose (host/io/mesh_io.h), and
// meshes/<index>_left.* for a pose's second hand.
#include "host/io/mesh_io.h"
#include "host/sinks/sinks.h"
#include "host/util/file_util.h"

namespace hs {

namespace {

class MeshFileSink final : public OutputSink {
public:
  using Writer = void (*)(const std::string&, const MeshView&);
  MeshFileSink(const char* extension, Writer writer) : extension_(extension), writer_(writer) {}

  void listFiles(const RunContext& run, RunFileList& out) const override {
    out.per_pose.push_back(fileOf("{pose}"));
    if (run.hands == 2) out.per_pose.push_back(fileOf("{pose}_left"));
  }
  void begin(const RunContext& run) override {
    out_dir_ = run.out_dir;
    makeDirectories(out_dir_ + "/meshes");
  }
  void writePose(const PoseResult& pose, PoseFiles& files) override {
    const std::string rel = fileOf(pose.name);
    writer_(out_dir_ + "/" + rel, pose.mesh);
    files.add("mesh", rel);
    if (pose.second) { // the second hand's own file (a left hand)
      const std::string left = fileOf(pose.name + "_left");
      writer_(out_dir_ + "/" + left, pose.second->mesh);
      files.add("mesh_left", left);
    }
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
