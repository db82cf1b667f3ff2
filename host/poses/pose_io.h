// handsynth: whole pose files in memory (tests, small tools) and the joint-limit check.
#pragma once

#include "host/model/profile.h"
#include "host/poses/pose_batch.h"

#include <cstddef>
#include <string>

namespace hs {

// Reads a whole pose file (".csv" or ".npy", the rules of openPoseFile in
// host/poses/pose_source.h) without checking the joint limits (applyLimits does that).
PoseBatch readPoses(const std::string& path, const HandProfile& profile);

// Check every value against the profile's limits, then its coupled limits (HandProfile::coupled).
// Out of range: with clamp == false throws hs::Error naming `path`, the row (1-based) and the
// DOF (a coupled limit: both DOFs); with clamp == true clamps in place (a coupled DOF down to
// its limit at the other DOF's value). Returns the number of values clamped.
size_t applyLimits(PoseBatch& batch, const HandProfile& profile, bool clamp,
                   const std::string& path);

} // namespace hs
