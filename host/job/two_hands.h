// handsynth: two hands in one scene (docs/scenes.md "Two hands"). With `generate --hands 2`
// every pose's scene gets a second hand, a left one, beside the pose's right hand: its
// articulation drawn from the prior (`sample --mode prior`, no global motion of its own), its
// placement relative to the first hand from one of the documented arrangements, redrawn while
// the two hands interpenetrate deeper than the sampler's allowance (the runs' exact measure over
// both hands at kPenetrationTess). Everything about pose k's second hand comes from counters
// seeded by (seed, k).
#pragma once

#include "host/model/layout.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/sampler.h"
#include "host/render/penetration.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hs {

// How the second hand is placed relative to the first (drawn per pose, each with probability
// 1/4, kept through the pose's redraws), in the first hand's rest frame (fingers -z, back +y,
// thumb -x), before its global motion, turning about the palm's centre (0, 0, -60) mm:
//   facing   palm to palm, the second turned 180 deg about the fingers' axis, 70-120 mm below
//            the first along its palm normal (fingers and thumbs side by side, as in prayer);
//   stacked  on the back of the first, the same way up, 40-70 mm above it, turned up to +-40
//            deg about the palm normal;
//   side     beside the first, little finger to little finger, 95-140 mm to its ulnar side;
//   crossing in front of the first's palm, turned 70-110 deg about the palm normal, 50-100 mm
//            below it: it hides part of the first from a camera on the palm side;
// each with a further rotation of up to +-15 deg about every axis and an offset of up to +-15 mm
// along every axis.
// kFile: a pose file's second hand (its left_* columns), placed as the file says.
enum class HandArrangement { kFacing, kStacked, kSide, kCrossing, kFile };
// "facing", "stacked", "side", "crossing", "file"
const std::vector<std::string>& handArrangementNames();

// The second hand of one pose.
struct SecondHand {
  float dofs[kNumDofs] = {}; // file units; a left hand: the mirror image of the right hand
                             // these DOFs pose (host/model/hand_side.h)
  HandArrangement arrangement = HandArrangement::kFacing;
  int attempts = 1;          // draws used (1: the first was accepted)
  double penetration_mm = 0; // the deepest of both hands' parts in each other (the measure's)
  bool unresolved = false;   // no attempt within the allowance: the least deep was kept
};

// Draws second hands for the poses of one run (read-only after construction; thread-safe).
class SecondHands {
public:
  // check: the second hand's own plausibility (the sampler's, host/job/sample.h
  // makePenetrationCheck); tess: the tessellation of the measure across the hands (the runs':
  // kPenetrationTess); max_penetration_mm: the allowance (the sampler's default, 1 mm);
  // attempts: redraws allowed.
  SecondHands(const HandProfile& profile, uint64_t seed, PenetrationCheck check, int tess,
              double max_penetration_mm = 1.0, int attempts = 32);
  ~SecondHands();
  // Pose `index`'s second hand beside the first hand posed by `first` (file units) with
  // `first_rig` (the profile's, or a shaped one; the second hand has the profile's).
  SecondHand draw(size_t index, const float* first, const HsRig& first_rig) const;
  // A pose file's second hand `second` (its left_* columns) beside `first`: arrangement kFile,
  // one draw, its penetration into the first measured (never redrawn: unresolved when over the
  // allowance).
  SecondHand given(const float* second, const float* first, const HsRig& first_rig) const;
  // Both hands' penetration (the first's parts, then the second's) for the first hand `first`
  // and the second `second` (DOFs of its right-hand mirror image), at the model's tessellation.
  Penetration measure(const float* first, const HsRig& first_rig, const float* second) const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace hs
