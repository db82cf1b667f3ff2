#include "host/poses/random_poses.h"

#include "host/util/error.h"

#include <string>

namespace hs {

void randomPoses(float* out, const HandProfile& profile, uint64_t seed, size_t first_index,
                 size_t count, const RandomPoseRange& range) {
  auto bound = [&](int i) {
    return i >= HS_DOF_T_X     ? range.max_translation_mm
           : i >= HS_DOF_ROT_X ? range.max_rotation_deg
                               : range.max_joint_deg;
  };
  for (size_t p = 0; p < count; ++p) {
    const size_t index = first_index + p;
    for (int i = 0; i < kNumDofs; ++i) {
      const UniformRange r = uniformRange(profile.limits[size_t(i)], bound(i));
      if (r.empty())
        throw Error(std::string("random poses: DOF '") + dofTable()[size_t(i)].name +
                    "': the range bound " + std::to_string(bound(i)) +
                    " excludes the profile's limits");
      out[p * kNumDofs + size_t(i)] = float(r.at(uniform01(seed, index, uint64_t(i))));
    }
    // A coupled DOF: the same u over its range at the pose's value of the DOF it depends on.
    float* pose = out + p * kNumDofs;
    for (const CoupledLimit& c : profile.coupled) {
      const UniformRange r = uniformRange(limitInPose(profile, c.dof, pose), bound(c.dof));
      if (r.empty())
        throw Error(std::string("random poses: DOF '") + dofTable()[size_t(c.dof)].name +
                    "': the range bound " + std::to_string(bound(c.dof)) +
                    " excludes its coupled limits");
      pose[c.dof] = float(r.at(uniform01(seed, index, uint64_t(c.dof))));
    }
  }
}

std::vector<float> randomPoses(const HandProfile& profile, uint64_t seed, size_t count,
                               const RandomPoseRange& range) {
  std::vector<float> out(count * kNumDofs);
  randomPoses(out.data(), profile, seed, 0, count, range);
  return out;
}

} // namespace hs
