// handsynth: poses that are already in memory (a front end's arrays, e.g. the Python module's
// numpy input) as a PoseSource, checked by the same rules as a pose file.
#pragma once

#include "host/poses/pose_source.h"

#include <memory>
#include <string>

namespace hs {

// `count` poses of kNumDofs floats (file units, canonical order) and optionally their hand
// shapes (count x kShapeDims, or null) and ids (count strings, or null: none). Every value is
// checked (or clamped) against the profile's limits and the shape range up front, as applyLimits
// does (host/poses/pose_io.h): hs::Error naming `origin`, the 1-based row and the column. The
// poses get global indices first_index, first_index + 1, ...
std::unique_ptr<PoseSource> makeArrayPoseSource(std::string origin, const HandProfile& profile,
                                                const float* poses, size_t count,
                                                const float* shapes, const std::string* ids,
                                                size_t first_index, bool clamp);

} // namespace hs
