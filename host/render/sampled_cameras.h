// handsynth: sampled cameras: K views per pose drawn around the hand, a
// CameraProvider like the fixed presets. View k of pose i depends only on (seed, i, k).
// Each view: the camera on a sphere sector around the centre of the pose's 21 keypoints (hand
// space; azimuth from +z toward +x, elevation toward +y, the back of the hand), at a distance
// in a range, looking at that centre plus a jitter, image "up" toward the fingertips rolled by
// a random angle, focal length a factor of min(W, H) times a jitter, principal point
// jittered. Named setups fix the sector (docs/sampling-and-cameras.md "Sampled cameras"). A view
// whose keypoints do not all project into the image with a margin, or whose keypoints' box is
// smaller than min_pixels along both axes, is drawn again, up to 64 times; when none passes, the
// in-frame draw with the largest box is kept (else the last). `fit` > 0 instead frames every view
// so that the keypoints' bounding box spans that fraction of min(W, H) (training crops): focal
// length from the box, centred. A camera within kArmConeDeg of the forearm's axis behind the
// wrist (looking along the arm, which would hide the hand) is drawn again, whatever `fit`.
#pragma once

#include "host/model/profile.h"
#include "host/render/camera_provider.h"

#include <cstdint>
#include <string>
#include <vector>

namespace hs {

constexpr double kArmConeDeg = 30;

struct CameraSampling {
  std::string setup = "sphere"; // sphere, egocentric, desk, third-person
  size_t views = 4;
  uint64_t seed = 0;
  int width = 256, height = 256;
  double fit = 0;        // 0: off; else the keypoints' box over min(W, H), in (0, 1]
  double min_pixels = 0; // the keypoints' box spans at least this many pixels (its longer side)
};

// Throws hs::Error naming the setup or value when invalid.
class SampledCameras final : public CameraProvider {
public:
  explicit SampledCameras(CameraSampling options);
  void camerasFor(size_t index, const float* pose_file_units, const HsRig& rig,
                  std::vector<Camera>& out) const override;
  size_t viewsPerPose() const override { return options_.views; }
  std::vector<std::string> viewNames() const override;

  struct Sector {
    double az_lo, az_hi, el_lo, el_hi, dist_lo, dist_hi; // degrees, mm
    double focal_lo, focal_hi;                           // x min(W, H)
    double roll_deg;                                     // +-
  };
  static const std::vector<std::string>& setupNames();

private:
  CameraSampling options_;
  Sector sector_;
};

} // namespace hs
