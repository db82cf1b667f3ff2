// handsynth: the 21 keypoints of a pose seen by one camera: camera-space position, pixel
// position and visibility against the view's depth map.
#pragma once

#include "host/render/camera.h"
#include "kernels/hand_model.h"

#include <cstddef>

#include <array>
#include <string>
#include <vector>

namespace hs {

// Fixed margin of projectKeypoints without per-keypoint margins (the manifest uses
// keypointMargins): joints sit on the bone axis, inside the skin, so the surface over a
// visible joint is up to a finger's half-thickness (about 12 mm) closer to the camera.
constexpr double kKeypointVisibilityMarginMm = 15.0;

// The 21 annotation keypoints of a pose (MediaPipe order) from its skeleton (hs_skeleton): the
// joint centres, except the five fingertips (4, 8, 12, 16, 20), which lie on the skin at the
// tip, as hand data sets (MANO-based ones, MediaPipe, FreiHAND) put them: the apex of the tip
// cap (hs_tip_apex, the same point the cap's control net is built on).
//   out: kJointFloatsPerPose floats (21 x (x, y, z), mm)
void handKeypoints(float* out, const HsRig& rig, const HsSkeleton& sk);

// The keypoints' names in that order ("mediapipe21": wrist, thumb_cmc .. thumb_tip, index_mcp
// .. index_tip, middle_*, ring_*, little_*; MediaPipe calls the little finger "pinky").
const std::array<const char*, HS_NUM_JOINTS>& keypointNames();

// Other data sets' joint orders for the written annotations (--joint-order): output index k
// holds mediapipe21 keypoint order[k]. "mediapipe21" (identity); "ho3d21": MANO's 16 joints
// (wrist, index, middle, pinky, ring, thumb; 3 each) then the tips thumb, index, middle, ring,
// pinky (HO-3D, and manopth-style MANO layers); "interhand21": per finger tip to base (thumb,
// index, middle, ring, pinky), then the wrist (InterHand2.6M); "rhd21": the wrist, then per
// finger tip to base (thumb .. pinky; the Rendered Hand Pose data set, RHD). Throws hs::Error
// on other names.
using JointOrder = std::array<int, HS_NUM_JOINTS>;
const JointOrder& jointOrder(const std::string& name);
const std::vector<std::string>& jointOrderNames();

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
// margins_mm: per keypoint, how far in front of it (along the optical axis) a surface may lie
// and the keypoint still count as visible (keypointMargins), or null for
// kKeypointVisibilityMarginMm for every keypoint.
ViewKeypoints projectKeypoints(const Camera& camera, const float* joints_hand, const float* depth,
                               const double* margins_mm = nullptr);

// Tessellation and rasterization slack added to every model margin: the mesh is within the
// chord sagitta (0.69 mm at T = 4) of the surface, and depth is interpolated per pixel.
constexpr double kKeypointSurfaceToleranceMm = 1.5;

// Per-keypoint visibility margins from the model, for one view: how deep keypoint k lies under
// its own finger's skin along the ray toward the camera centre, converted to camera z, plus
// kKeypointSurfaceToleranceMm. A joint's section is the model's ellipse about the bone axis
// (half-width w along e, half-height t along n; the means of the two bones meeting there, in the
// frame of the bone leaving the joint): along a ray of unit direction v the skin is
//   s = 1 / sqrt((v.e / w)^2 + (v.n / t)^2)
// away, at most the bone's length (a ray along the finger stays inside it). Fingertips
// (handKeypoints puts them on the skin) have s = 0; the wrist uses the middle metacarpal's
// section. sk: the pose's skeleton (bone frames); keypoints as from handKeypoints.
void keypointMargins(double* margins_mm, const HsRig& rig, const HsSkeleton& sk,
                     const Camera& camera, const float* keypoints);

} // namespace hs
