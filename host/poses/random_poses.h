// handsynth: uniform random poses inside a profile's joint limits (tests, benchmarks, and the
// simplest sampler). Counter-based: pose k depends only on (seed, k), never on how many poses
// are drawn or in which order, so any range of indices can be drawn on its own.
#pragma once

#include "host/model/profile.h"
#include "host/util/random.h" // uniform01

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace hs {

// Each DOF is uniform over the profile's limits intersected with these bounds.
struct RandomPoseRange {
  double max_joint_deg = std::numeric_limits<double>::infinity();    // |finger/thumb angle|
  double max_rotation_deg = std::numeric_limits<double>::infinity(); // |rot_x|, |rot_y|, |rot_z|
  double max_translation_mm = 0;                                     // |tx|, |ty|, |tz|
};

// Poses first_index .. first_index + count - 1 into `out` (count x kNumDofs, file units).
void randomPoses(float* out, const HandProfile& profile, uint64_t seed, size_t first_index,
                 size_t count, const RandomPoseRange& range = {});
std::vector<float> randomPoses(const HandProfile& profile, uint64_t seed, size_t count,
                               const RandomPoseRange& range = {});

} // namespace hs
