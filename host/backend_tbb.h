// handsynth: the oneTBB (and serial) back end: control nets and surface samples for a batch.
//
// Backends are siblings with identical flat signatures (OpenSubdiv's CpuEvaluator /
// TbbEvaluator): the caller picks one. All math comes from kernels/hand_model.h.
#pragma once

#include "host/topology.h"
#include "kernels/hand_model.h"

#include <cstddef>

namespace hs {

// Sizes of the flat per-pose arrays.
constexpr size_t kCtrlFloatsPerPose = size_t(HS_NUM_PATCHES) * HS_CTRL_PER_PATCH * 4;
constexpr size_t kJointFloatsPerPose = size_t(HS_NUM_JOINTS) * 3;

// Skeleton + control nets for `count` poses.
//   dofs:   count x HS_NUM_DOFS, kernel units (radians, mm), canonical order
//   ctrl:   count x kCtrlFloatsPerPose: patch p, point [i][j] at ((p*16) + i*4 + j) * 4: x y z w
//   joints: count x kJointFloatsPerPose (21 joints x, y, z in mm), may be null
void controlNetsTbb(float* ctrl, float* joints, const HsRig& rig, const float* dofs, size_t count);
void controlNetsSerial(float* ctrl, float* joints, const HsRig& rig, const float* dofs,
                       size_t count);

// Surface samples for `count` poses on the topology's grid.
//   positions, normals: count x topo.vertex_count x 3 floats (mm; unit vectors)
void surfacesTbb(float* positions, float* normals, const Topology& topo, const float* ctrl,
                 size_t count);
void surfacesSerial(float* positions, float* normals, const Topology& topo, const float* ctrl,
                    size_t count);

// One pose, one patch: the unit of work both loops share.
void evaluatePatch(float* positions, float* normals, const Topology& topo, const float* patch_ctrl,
                   int patch);

} // namespace hs
