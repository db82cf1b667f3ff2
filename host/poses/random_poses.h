// handsynth: uniform random poses inside a profile's joint limits (coupled ones included) (tests,
// benchmarks, and the simplest sampler). Counter-based: pose k depends only on (seed, k), never on
// how many poses are drawn or in which order, so any range of indices can be drawn on its own.
#pragma once

#include "host/model/profile.h"
#include "host/util/random.h" // uniform01

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace hs {

// The one uniform draw of a DOF, shared by randomPoses and the sampler (host/poses/sampler.h):
// the profile's limits [lo, hi] intersected with [-bound, bound]; at(u), u in [0, 1], is
// lo + (hi - lo) u, kept inside [lo, hi] against rounding. Empty when the bound excludes the
// limits (lo > hi): at() is then not defined.
struct UniformRange {
  double lo = 0, hi = 0;
  bool empty() const { return !(lo <= hi); }
  double at(double u) const { return std::clamp(lo + (hi - lo) * u, lo, hi); }
};
inline UniformRange uniformRange(const DofLimit& limit,
                                 double bound = std::numeric_limits<double>::infinity()) {
  return {std::max(double(limit.lo), -bound), std::min(double(limit.hi), bound)};
}

// Each DOF is uniform over the profile's limits intersected with these bounds; a coupled DOF
// (HandProfile::coupled) over its coupled range at the pose's value of the DOF it depends on
// (the same u: where the coupling does not bite, the value of the uncoupled draw).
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
