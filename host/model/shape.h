// handsynth: hand shape (ours; the paper has one hand): a small explicit vector of
// factors around the profile's mean hand. The profile stays the mean shape (every factor 1);
// a shaped hand is the profile's rig rebuilt with its sizes scaled (shapedRig), so every
// consumer of a rig (kernels, keypoints, cameras, control-net files) sees the same hand.
//
// The 12 factors, in canonical order (the column order after the DOFs in .npy pose files):
//   shape_scale                 every length of the hand (an isotropic scale about the wrist)
//   shape_length_<chain> x 5    the chain's three movable bones and its fingertip dome
//                               (thumb: metacarpal, proximal, distal; fingers: the phalanges)
//   shape_breadth_<chain> x 5   the half-width and half-height of the chain's bones (the fixed
//                               one too: it sets the knuckle ring) and its fingertip pad (the
//                               finger's breadth and thickness)
//   shape_palm_breadth          the palm across (x): knuckle and carpal positions, the palm
//                               sections' half-breadths, the fixed bones' half-widths
// Chains thumb, index, middle, ring, little. Factors multiply; a given factor must lie in
// [kShapeMin, kShapeMax] (a sanity range, far outside any adult population).
#pragma once

#include "kernels/hand_model.h"

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace hs {

struct HandProfile;

constexpr int kShapeDims = 12;
constexpr int kShapeScale = 0;
constexpr int kShapeLength = 1;  // + chain
constexpr int kShapeBreadth = 6; // + chain
constexpr int kShapePalmBreadth = 11;
constexpr float kShapeMin = 0.7f, kShapeMax = 1.3f;

struct ShapeInfo {
  const char* name; // CSV column name, e.g. "shape_length_index"
  // Population spread (standard deviation of the factor) the sampler draws with,
  // docs/hand-model.md "Hand shapes" (approximate values and their sources).
  double sd;
};

const std::array<ShapeInfo, kShapeDims>& shapeTable();
// Index of a factor by name, or -1.
int findShape(std::string_view name);

// The mean shape: every factor 1.
std::array<float, kShapeDims> meanShape();
bool isMeanShape(const float* shape);

// The profile's rig for a hand of this shape (kShapeDims factors, each in [kShapeMin,
// kShapeMax]): bit-identical to profile.rig for the mean shape.
HsRig shapedRig(const HandProfile& profile, const float* shape);

// A shape drawn from the population spread: factor i = 1 + sd_i z_i, z_i standard normal
// truncated at +-2.5 (z from the inverse normal CDF of one counter-based uniform, so the draw
// depends only on (seed, index, stream_base + i)).
void sampleShape(float* shape, uint64_t seed, uint64_t index, uint64_t stream_base);

} // namespace hs
