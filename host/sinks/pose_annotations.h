// handsynth: the annotations of one evaluated pose, as the manifest records them and the
// in-memory front ends return them (the Python module): the 21 keypoints in hand space, and per
// view their camera-space and pixel positions, their visibility and the hand's 2-D box. One
// implementation for both, so arrays and records hold the same numbers.
#pragma once

#include "host/model/layout.h"
#include "host/render/keypoints.h"
#include "host/render/raster.h"
#include "host/sinks/output_sink.h"

#include <array>

namespace hs {

// The pose's keypoints (handKeypoints, MediaPipe order) and skeleton, both mirrored in x for a
// left hand (the section axes' signs do not matter to the margins).
struct PoseKeypoints {
  float hand[kJointFloatsPerPose];
  HsSkeleton skeleton;
};
PoseKeypoints poseKeypoints(const PoseResult& pose);
// The same of the pose's second hand (a left hand: mirrored).
PoseKeypoints secondHandKeypoints(const SecondHandView& second);

// Keypoints of view `view` of the pose: projected, with the model's per-keypoint visibility
// margins (keypointMargins) against the view's depth map.
ViewKeypoints viewKeypoints(const PoseKeypoints& keypoints, const PoseResult& pose, size_t view);
// The same for a hand of rig `rig` (the second hand's) in view `view`.
ViewKeypoints viewKeypoints(const PoseKeypoints& keypoints, const HsRig& rig, const PoseView& view);

// The hand's 2-D box in a view: [x0, y0, x1, y1] pixels covered (x1, y1 exclusive), from the
// part map without the forearm stub; false (box untouched) when the hand is not in the image.
// part_offset: the hand's parts are partNames()' ids plus it (a second hand's: 32).
bool handBox(const RasterMaps& maps, std::array<int, 4>& box, uint32_t part_offset = 0);

} // namespace hs
