// handsynth: a batch of pose vectors, the unit poses travel in from a source to the evaluator.
#pragma once

#include "host/model/dofs.h"

#include <cstddef>
#include <string>
#include <vector>

namespace hs {

// N poses x kNumDofs floats in canonical DOF order and file units (degrees, mm).
struct PoseBatch {
  size_t count = 0;
  std::vector<float> values;    // count * kNumDofs
  std::vector<std::string> ids; // count entries; the CSV `id` column, else "" (none)
  const float* pose(size_t i) const { return values.data() + i * kNumDofs; }
  float* pose(size_t i) { return values.data() + i * kNumDofs; }
};

} // namespace hs
