#include "host/sinks/pose_annotations.h"

#include "host/model/topology.h"

#include <algorithm>

namespace hs {

namespace {

void mirrorSkeleton(HsSkeleton& sk) {
  for (HsVec3& j : sk.joint) j.x = -j.x;
  for (HsBone& b : sk.bone) b.start.x = -b.start.x, b.d.x = -b.d.x, b.n.x = -b.n.x, b.e.x = -b.e.x;
  sk.origin.x = -sk.origin.x;
  sk.axis_x.x = -sk.axis_x.x, sk.axis_y.x = -sk.axis_y.x, sk.axis_z.x = -sk.axis_z.x;
}

} // namespace

PoseKeypoints poseKeypoints(const PoseResult& pose) {
  PoseKeypoints k;
  hs_skeleton(pose.rig, pose.dofs_kernel, &k.skeleton);
  handKeypoints(k.hand, *pose.rig, k.skeleton);
  if (pose.left) {
    mirrorSkeleton(k.skeleton);
    for (int j = 0; j < HS_NUM_JOINTS; ++j) k.hand[j * 3] = -k.hand[j * 3];
  }
  return k;
}

PoseKeypoints secondHandKeypoints(const SecondHandView& second) {
  PoseKeypoints k;
  hs_skeleton(second.rig, second.dofs_kernel, &k.skeleton);
  handKeypoints(k.hand, *second.rig, k.skeleton);
  mirrorSkeleton(k.skeleton);
  for (int j = 0; j < HS_NUM_JOINTS; ++j) k.hand[j * 3] = -k.hand[j * 3];
  return k;
}

ViewKeypoints viewKeypoints(const PoseKeypoints& keypoints, const HsRig& rig, const PoseView& v) {
  double margins[HS_NUM_JOINTS];
  keypointMargins(margins, rig, keypoints.skeleton, *v.camera, keypoints.hand);
  return projectKeypoints(*v.camera, keypoints.hand, v.maps->depth.data(), margins);
}

ViewKeypoints viewKeypoints(const PoseKeypoints& keypoints, const PoseResult& pose, size_t view) {
  return viewKeypoints(keypoints, *pose.rig, pose.views[view]);
}

bool handBox(const RasterMaps& m, std::array<int, 4>& box, uint32_t part_offset) {
  const uint32_t forearm = forearmPartId() + part_offset;
  const uint32_t lo = part_offset + 1, hi = part_offset + uint32_t(partNames().size());
  int x0 = m.width, y0 = m.height, x1 = -1, y1 = -1;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x)
      if (const uint32_t p = m.part[size_t(y) * size_t(m.width) + size_t(x)];
          p >= lo && p < hi && p != forearm) // the hand's, not a background surface
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  if (x1 < 0) return false;
  box = {x0, y0, x1 + 1, y1 + 1};
  return true;
}

} // namespace hs
