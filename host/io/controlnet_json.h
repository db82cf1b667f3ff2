// handsynth: controlnets/<index>.json, one pose's joints, bone frames and control points
// (docs/conventions.md "Outputs").
#pragma once

#include "host/model/topology.h"
#include "kernels/hand_model.h"

#include <string>

namespace hs {

// dofs_kernel: kDofFloatsPerPose values in kernel units; ctrl: kCtrlFloatsPerPose floats as the
// evaluators fill them.
std::string controlNetJson(const Topology& topo, const HsRig& rig, const float* dofs_kernel,
                           const float* ctrl);

} // namespace hs
