#include "host/render/keypoints.h"

#include "host/util/error.h"
#include "host/util/names.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace hs {

const std::vector<std::string>& jointOrderNames() {
  static const std::vector<std::string> names = {"mediapipe21", "ho3d21", "interhand21", "rhd21"};
  return names;
}

const JointOrder& jointOrder(const std::string& name) {
  static const JointOrder mediapipe = {0,  1,  2,  3,  4,  5,  6,  7,  8,  9, 10,
                                       11, 12, 13, 14, 15, 16, 17, 18, 19, 20};
  static const JointOrder ho3d = {0,  5,  6, 7, 9, 10, 11, 17, 18, 19, 13,
                                  14, 15, 1, 2, 3, 4,  8,  12, 16, 20};
  static const JointOrder interhand = {4, 3,  2,  1,  8,  7,  6,  5,  12, 11, 10,
                                       9, 16, 15, 14, 13, 20, 19, 18, 17, 0};
  static const JointOrder rhd = {0,  4, 3,  2,  1,  8,  7,  6,  5,  12, 11,
                                 10, 9, 16, 15, 14, 13, 20, 19, 18, 17};
  if (name == "mediapipe21") return mediapipe;
  if (name == "ho3d21") return ho3d;
  if (name == "interhand21") return interhand;
  if (name == "rhd21") return rhd;
  throw Error("--joint-order: unknown order '" + name + "' (" + joinNames(jointOrderNames()) + ")");
}

const std::array<const char*, HS_NUM_JOINTS>& keypointNames() {
  static const std::array<const char*, HS_NUM_JOINTS> names = {
      "wrist",      "thumb_cmc",  "thumb_mcp", "thumb_ip",   "thumb_tip",  "index_mcp",
      "index_pip",  "index_dip",  "index_tip", "middle_mcp", "middle_pip", "middle_dip",
      "middle_tip", "ring_mcp",   "ring_pip",  "ring_dip",   "ring_tip",   "little_mcp",
      "little_pip", "little_dip", "little_tip"};
  return names;
}

void handKeypoints(float* out, const HsRig& rig, const HsSkeleton& sk) {
  for (int j = 0; j < HS_NUM_JOINTS; ++j) {
    const int c = j == 0 ? 0 : (j - 1) / HS_BONES_PER_CHAIN;
    const bool tip = j > 0 && j - hs_chain_root_joint(c) == HS_BONES_PER_CHAIN - 1;
    const HsVec3 p = tip ? hs_tip_apex(&rig, &sk, c) : sk.joint[j];
    out[j * 3] = p.x;
    out[j * 3 + 1] = p.y;
    out[j * 3 + 2] = p.z;
  }
}

ViewKeypoints projectKeypoints(const Camera& cam, const float* joints_hand, const float* depth,
                               const double* margins_mm) {
  ViewKeypoints k;
  for (int j = 0; j < HS_NUM_JOINTS; ++j) {
    const double p_hand[3] = {joints_hand[j * 3], joints_hand[j * 3 + 1], joints_hand[j * 3 + 2]};
    const std::array<double, 3> pc = cam.toCamera(p_hand);
    const bool front = pc[2] > 0;
    const std::array<double, 2> px =
        front ? cam.project(pc) : std::array<double, 2>{std::nan(""), std::nan("")};
    bool vis = false;
    if (depth && front && px[0] >= 0 && px[1] >= 0 && px[0] < cam.width && px[1] < cam.height) {
      const float z = depth[size_t(int(px[1])) * size_t(cam.width) + size_t(int(px[0]))];
      const double margin = margins_mm ? margins_mm[j] : kKeypointVisibilityMarginMm;
      vis = !(double(z) < pc[2] - margin);
    }
    k.camera[size_t(j)] = pc;
    k.pixel[size_t(j)] = px;
    k.in_front[size_t(j)] = front;
    k.visible[size_t(j)] = vis;
  }
  return k;
}

void keypointMargins(double* margins_mm, const HsRig& rig, const HsSkeleton& sk, const Camera& cam,
                     const float* keypoints) {
  const std::array<double, 3> centre = cam.centreInHand();
  for (int j = 0; j < HS_NUM_JOINTS; ++j) {
    const double p[3] = {keypoints[j * 3], keypoints[j * 3 + 1], keypoints[j * 3 + 2]};
    // Which section: joint j = root + k of chain c sits at the start of bone k + 1.
    int c = 2, bone_in = 0, bone_out = 0;
    bool tip = false;
    if (j > 0) {
      c = (j - 1) / HS_BONES_PER_CHAIN;
      const int k = j - hs_chain_root_joint(c);
      tip = k == HS_BONES_PER_CHAIN - 1;
      bone_in = k, bone_out = k + 1;
    }
    double s = 0;
    if (!tip) {
      const HsBone& b = sk.bone[c * HS_BONES_PER_CHAIN + bone_out];
      const double w = 0.5 * (double(rig.half_width[c][bone_in]) + rig.half_width[c][bone_out]);
      const double t = 0.5 * (double(rig.half_height[c][bone_in]) + rig.half_height[c][bone_out]);
      double v[3], len = 0;
      for (int r = 0; r < 3; ++r) {
        v[r] = centre[r] - p[r];
        len += v[r] * v[r];
      }
      len = std::sqrt(len);
      const double ve = (v[0] * b.e.x + v[1] * b.e.y + v[2] * b.e.z) / len;
      const double vn = (v[0] * b.n.x + v[1] * b.n.y + v[2] * b.n.z) / len;
      const double q = (ve / w) * (ve / w) + (vn / t) * (vn / t);
      s = q > 0 ? std::min(1.0 / std::sqrt(q), double(b.length)) : double(b.length);
    }
    // Along the ray toward the camera centre, z_cam falls by s z / |p_cam|.
    const std::array<double, 3> pc = cam.toCamera(p);
    const double dist = std::sqrt(pc[0] * pc[0] + pc[1] * pc[1] + pc[2] * pc[2]);
    const double along_z = dist > 0 && pc[2] > 0 ? s * pc[2] / dist : s;
    margins_mm[j] = along_z + kKeypointSurfaceToleranceMm;
  }
}

} // namespace hs
