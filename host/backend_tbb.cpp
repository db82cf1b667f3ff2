#include "host/backend_tbb.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace hs {

namespace {

void controlNetOne(float* ctrl, float* joints, const HsRig& rig, const float* dofs) {
  HsSkeleton sk;
  hs_skeleton(&rig, dofs, &sk);
  hs_control_net(&rig, &sk, ctrl);
  if (joints)
    for (int j = 0; j < HS_NUM_JOINTS; ++j) {
      joints[j * 3 + 0] = sk.joint[j].x;
      joints[j * 3 + 1] = sk.joint[j].y;
      joints[j * 3 + 2] = sk.joint[j].z;
    }
}

} // namespace

void controlNetsSerial(float* ctrl, float* joints, const HsRig& rig, const float* dofs,
                       size_t count) {
  for (size_t i = 0; i < count; ++i)
    controlNetOne(ctrl + i * kCtrlFloatsPerPose,
                  joints ? joints + i * kJointFloatsPerPose : nullptr, rig, dofs + i * HS_NUM_DOFS);
}

void controlNetsTbb(float* ctrl, float* joints, const HsRig& rig, const float* dofs, size_t count) {
  tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 16),
                    [&](const tbb::blocked_range<size_t>& r) {
                      controlNetsSerial(ctrl + r.begin() * kCtrlFloatsPerPose,
                                        joints ? joints + r.begin() * kJointFloatsPerPose : nullptr,
                                        rig, dofs + r.begin() * HS_NUM_DOFS, r.size());
                    });
}

void evaluatePatch(float* positions, float* normals, const Topology& topo, const float* patch_ctrl,
                   int patch) {
  const int g = topo.grid;
  const int collapse = topo.patches[size_t(patch)].collapse;
  for (int a = 0; a < g; ++a)
    hs_eval_patch_row(patch_ctrl, topo.tess, a, collapse, topo.basis.data(), topo.dbasis.data(),
                      positions + size_t(a) * g * 3, normals + size_t(a) * g * 3);
}

namespace {

void evaluateRange(float* positions, float* normals, const Topology& topo, const float* ctrl,
                   size_t first, size_t last) {
  const size_t per_patch = size_t(topo.grid) * topo.grid;
  for (size_t item = first; item < last; ++item) {
    size_t pose = item / HS_NUM_PATCHES, patch = item % HS_NUM_PATCHES;
    size_t vertex = pose * topo.vertex_count + patch * per_patch;
    evaluatePatch(positions + vertex * 3, normals + vertex * 3, topo,
                  ctrl + pose * kCtrlFloatsPerPose + patch * HS_CTRL_PER_PATCH * 4, int(patch));
  }
}

} // namespace

void surfacesSerial(float* positions, float* normals, const Topology& topo, const float* ctrl,
                    size_t count) {
  evaluateRange(positions, normals, topo, ctrl, 0, count * HS_NUM_PATCHES);
}

void surfacesTbb(float* positions, float* normals, const Topology& topo, const float* ctrl,
                 size_t count) {
  // Work item = (pose, patch); results do not depend on the partition.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, count * HS_NUM_PATCHES, 8),
                    [&](const tbb::blocked_range<size_t>& r) {
                      evaluateRange(positions, normals, topo, ctrl, r.begin(), r.end());
                    });
}

} // namespace hs
