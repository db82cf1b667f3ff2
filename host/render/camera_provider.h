// handsynth: which cameras view each pose. The pipeline asks the provider per pose, so a
// per-pose camera (sampled, fitted to the hand) is one new provider, not a pipeline change.
#pragma once

#include "host/render/camera.h"
#include "kernels/hand_model.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hs {

class CameraProvider {
public:
  virtual ~CameraProvider() = default;
  // The views of pose `index` (global 0-based pose index; pose_file_units: kNumDofs values in
  // file units; rig: the pose's hand, which may be shaped) into `out` (replaced). Called from
  // many threads at once for different poses.
  virtual void camerasFor(size_t index, const float* pose_file_units, const HsRig& rig,
                          std::vector<Camera>& out) const = 0;
  // Every pose has this many views (manifest and file layout rely on it); >= 1.
  virtual size_t viewsPerPose() const = 0;
  // The views' camera names, the same for every pose (file names use them).
  virtual std::vector<std::string> viewNames() const = 0;
};

// The same cameras for every pose (the presets, a camera file).
class FixedCameras final : public CameraProvider {
public:
  explicit FixedCameras(std::vector<Camera> cameras) : cameras_(std::move(cameras)) {}
  void camerasFor(size_t, const float*, const HsRig&, std::vector<Camera>& out) const override {
    out = cameras_;
  }
  size_t viewsPerPose() const override { return cameras_.size(); }
  std::vector<std::string> viewNames() const override {
    std::vector<std::string> names;
    for (const Camera& cam : cameras_) names.push_back(cam.name);
    return names;
  }

private:
  std::vector<Camera> cameras_;
};

// The views of a run or a render call: fixed cameras (a preset, "all", a comma list or a camera
// file: host/render/camera.h loadCameras) or `views` sampled ones per pose
// (host/render/sampled_cameras.h).
struct ViewOptions {
  std::string cameras = "back";
  size_t views = 0; // > 0: sampled cameras
  std::string setup = "sphere";
  double fit = 0, min_pixels = 0;
  uint64_t camera_seed = 0;
  int width = 256, height = 256;
};

// The provider of `views` (throws hs::Error naming a bad camera spec or setup).
std::unique_ptr<CameraProvider> makeCameraProvider(const ViewOptions& views);

} // namespace hs
