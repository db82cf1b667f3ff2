// handsynth: the canonical pose vector (names, units, order).
#pragma once

#include "kernels/hand_model.h"

#include <array>
#include <string>
#include <string_view>

namespace hs {

constexpr int kNumDofs = HS_NUM_DOFS;

enum class DofUnit { kDegrees, kMillimetres };

struct DofInfo {
  const char* name;
  DofUnit unit;
};

// The 26 DOFs in canonical order (the column order of .npy pose files):
// index, middle, ring, little: <f>_mcp_flex, <f>_mcp_abd, <f>_pip_flex, <f>_dip_flex;
// thumb: thumb_cmc_flex, thumb_cmc_abd, thumb_mcp_flex, thumb_ip_flex;
// rot_x, rot_y, rot_z (degrees; R = Rz * Ry * Rx, x applied first), tx, ty, tz (mm).
const std::array<DofInfo, kNumDofs>& dofTable();

// Index of a DOF by name, or -1.
int findDof(std::string_view name);

const char* unitName(DofUnit unit);

// One pose from file units (degrees, mm) to kernel units (radians, mm). Both kNumDofs floats.
void poseToKernelUnits(float* out, const float* file_units);

} // namespace hs
