// handsynth: the 21 keypoints of a pose seen by one camera: camera-space position, pixel
// position and visibility against the view's depth map.
#pragma once

#include "host/render/camera.h"
#include "kernels/hand_model.h"

#include <array>

namespace hs {

// A keypoint counts as visible when it projects inside the image and no surface lies more than
// this far in front of it: joints sit on the bone axis, inside the skin, so the surface over a
// visible joint is up to a finger's half-thickness (about 12 mm) closer to the camera.
constexpr double kKeypointVisibilityMarginMm = 15.0;

struct ViewKeypoints {
  std::array<std::array<double, 3>, HS_NUM_JOINTS> camera; // camera space, mm
  std::array<std::array<double, 2>, HS_NUM_JOINTS> pixel;  // (u, v); NaN when not in front
  std::array<bool, HS_NUM_JOINTS> in_front;                // z > 0
  std::array<bool, HS_NUM_JOINTS> visible;
};

// joints_hand: 21 x (x, y, z) mm in hand space (MediaPipe order). depth: the view's depth map
// (camera.width x camera.height, row-major, +infinity background), or null: then no keypoint
// is visible. A keypoint is visible when it is in front of the camera, its pixel (u, v) lies in
// [0, width) x [0, height), and the depth at pixel (floor u, floor v) is not more than
// kKeypointVisibilityMarginMm in front of it.
ViewKeypoints projectKeypoints(const Camera& camera, const float* joints_hand, const float* depth);

} // namespace hs
