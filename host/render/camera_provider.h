// handsynth: which cameras view each pose. The pipeline asks the provider per pose, so a
// per-pose camera (sampled, fitted to the hand) is one new provider, not a pipeline change.
#pragma once

#include "host/render/camera.h"
#include "kernels/hand_model.h"

#include <cstddef>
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

} // namespace hs
