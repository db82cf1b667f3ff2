// handsynth: sizes of the flat per-pose arrays every stage exchanges, derived from the model's
// constants (kernels/hand_model.h). Both evaluators, the pipeline and the writers use these;
// none restates them.
#pragma once

#include "kernels/hand_model.h"

#include <cstddef>

namespace hs {

// Control points: patch p, point [i][j] (i across the bone, u; j along it, v) at
//   hs_patch_floats(p) + hs_point_floats(i, j) (kernels/hs_layout.h): x y z w.
constexpr size_t kCtrlFloatsPerPatch = size_t(HS_CTRL_PER_PATCH) * HS_FLOATS_PER_CTRL_POINT;
constexpr size_t kCtrlFloatsPerPose = size_t(HS_NUM_PATCHES) * kCtrlFloatsPerPatch;
// Joints: 21 x (x, y, z) mm, MediaPipe order.
constexpr size_t kJointFloatsPerPose = size_t(HS_NUM_JOINTS) * 3;
// Pose vector: canonical DOF order (host/model/dofs.h).
constexpr size_t kDofFloatsPerPose = HS_NUM_DOFS;

} // namespace hs
