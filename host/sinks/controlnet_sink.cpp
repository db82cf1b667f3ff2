// controlnets/<index>.json: one pose's joints, frames and control points
// (host/io/controlnet_json.h).
#include "host/io/controlnet_json.h"
#include "host/sinks/sinks.h"
#include "host/util/file_util.h"

namespace hs {

namespace {

std::string controlNetFile(const std::string& stem) {
  return "controlnets/" + stem + ".json";
}

class ControlNetSink final : public OutputSink {
public:
  void listFiles(const RunContext&, RunFileList& out) const override {
    out.per_pose.push_back(controlNetFile("{pose}"));
  }
  void begin(const RunContext& run) override {
    run_ = run;
    makeDirectories(run.out_dir + "/controlnets");
  }
  void writePose(const PoseResult& pose, PoseFiles& files) override {
    const std::string rel = controlNetFile(pose.name);
    writeFileAtomic(run_.out_dir + "/" + rel,
                    controlNetJson(*run_.topo, *pose.rig, pose.dofs_kernel, pose.ctrl));
    files.add("controlnet", rel);
  }

private:
  RunContext run_;
};

} // namespace

std::unique_ptr<OutputSink> makeControlNetSink() {
  return std::make_unique<ControlNetSink>();
}

} // namespace hs
