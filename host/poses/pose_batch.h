// handsynth: a batch of pose vectors, the unit poses travel in from a source to the evaluator.
#pragma once

#include "host/model/dofs.h"
#include "host/model/shape.h"

#include <cstddef>
#include <string>
#include <vector>

namespace hs {

// N poses x kNumDofs floats in canonical DOF order and file units (degrees, mm).
struct PoseBatch {
  size_t count = 0;
  std::vector<float> values;    // count * kNumDofs
  std::vector<std::string> ids; // count entries; the CSV `id` column, else "" (none)
  // Optional per-pose data, empty when the source has none (PoseSource::hasShapes / hasTimes):
  std::vector<float> shapes; // count * kShapeDims hand-shape factors (host/model/shape.h)
  std::vector<double> times; // count timestamps, seconds (a sequence's frames)
  // count extra manifest fields from the source (",\"key\":value..."), or empty: the sampler's
  // draws per sample
  std::vector<std::string> record_fields;
  // count * kNumDofs: a second hand per pose (a pose file's left_* columns: the DOFs of the right
  // hand whose mirror image it is; host/job/two_hands.h), or empty (PoseSource::hasSecondHand).
  std::vector<float> second;
  const float* secondPose(size_t i) const { return second.data() + i * kNumDofs; }
  float* secondPose(size_t i) { return second.data() + i * kNumDofs; }
  const float* pose(size_t i) const { return values.data() + i * kNumDofs; }
  float* pose(size_t i) { return values.data() + i * kNumDofs; }
  // Pose i's shape factors, or null (the mean shape) when the batch has none.
  const float* shape(size_t i) const {
    return shapes.empty() ? nullptr : shapes.data() + i * kShapeDims;
  }
};

} // namespace hs
