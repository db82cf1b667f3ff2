// handsynth: pose batches from CSV or .npy files.
#pragma once

#include "host/dofs.h"
#include "host/profile.h"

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

// Read a pose file, by extension: ".csv" or ".npy" (anything else is an error).
//
// CSV: first line a header of DOF names (any order, any subset) and an optional `id` column;
// one pose per line; missing DOF columns take the profile's rest value. Errors (hs::Error, the
// message names the file, the 1-based data row, and the column): unknown or duplicate column,
// wrong field count, empty / non-numeric / non-finite field, empty file or header only.
//
// NPY: float32 or float64 little-endian, C order, shape (N, kNumDofs), columns in canonical
// order. Errors: bad magic or header, other dtype, other shape, truncated data, non-finite
// value (names row and column).
PoseBatch readPoses(const std::string& path, const HandProfile& profile);

// Check every value against the profile's limits. Out of range: with clamp == false throws
// hs::Error naming `path`, the row (1-based) and the DOF; with clamp == true clamps in place.
// Returns the number of values clamped.
size_t applyLimits(PoseBatch& batch, const HandProfile& profile, bool clamp,
                   const std::string& path);

} // namespace hs
