#include "host/model/dofs.h"

#include <cmath>

namespace hs {

const std::array<DofInfo, kNumDofs>& dofTable() {
  static const std::array<DofInfo, kNumDofs> table = {{
      {"index_mcp_flex", DofUnit::kDegrees},  {"index_mcp_abd", DofUnit::kDegrees},
      {"index_pip_flex", DofUnit::kDegrees},  {"index_dip_flex", DofUnit::kDegrees},
      {"middle_mcp_flex", DofUnit::kDegrees}, {"middle_mcp_abd", DofUnit::kDegrees},
      {"middle_pip_flex", DofUnit::kDegrees}, {"middle_dip_flex", DofUnit::kDegrees},
      {"ring_mcp_flex", DofUnit::kDegrees},   {"ring_mcp_abd", DofUnit::kDegrees},
      {"ring_pip_flex", DofUnit::kDegrees},   {"ring_dip_flex", DofUnit::kDegrees},
      {"little_mcp_flex", DofUnit::kDegrees}, {"little_mcp_abd", DofUnit::kDegrees},
      {"little_pip_flex", DofUnit::kDegrees}, {"little_dip_flex", DofUnit::kDegrees},
      {"thumb_cmc_flex", DofUnit::kDegrees},  {"thumb_cmc_abd", DofUnit::kDegrees},
      {"thumb_mcp_flex", DofUnit::kDegrees},  {"thumb_ip_flex", DofUnit::kDegrees},
      {"rot_x", DofUnit::kDegrees},           {"rot_y", DofUnit::kDegrees},
      {"rot_z", DofUnit::kDegrees},           {"tx", DofUnit::kMillimetres},
      {"ty", DofUnit::kMillimetres},          {"tz", DofUnit::kMillimetres},
  }};
  return table;
}

int findDof(std::string_view name) {
  const auto& table = dofTable();
  for (int i = 0; i < kNumDofs; ++i)
    if (name == table[i].name) return i;
  return -1;
}

const char* unitName(DofUnit unit) {
  return unit == DofUnit::kDegrees ? "deg" : "mm";
}

void poseToKernelUnits(float* out, const float* file_units) {
  const auto& table = dofTable();
  for (int i = 0; i < kNumDofs; ++i) {
    double v = file_units[i];
    out[i] = table[i].unit == DofUnit::kDegrees ? float(v * (M_PI / 180.0)) : float(v);
  }
}

} // namespace hs
