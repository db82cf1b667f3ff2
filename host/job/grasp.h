// handsynth: grasps (docs/scenes.md "Grasps"). A pose is opened, an object placed against its
// palm, and each finger's flexion advanced until the finger touches the object: a grasp without
// a grasp planner, plausible because nothing passes into the object and every finger stops at
// its surface (or closes fully when the object is out of its reach).
#pragma once

#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/render/penetration.h"
#include "host/render/scene_object.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace hs {

// A finger touches when its nearest vertex is within this distance of the object's surface.
constexpr double kGraspToleranceMm = 0.5;
// The input pose's flexions (the fingers', the thumb's CMC, MCP and IP) are scaled by this before
// the object is placed (a mostly open hand keeping a hint of the input's, the thumb out of the
// palm's way); the fingers' abductions and the global motion stay.
constexpr double kGraspOpenFraction = 0.2;
// The thumb opposes the fingers: its CMC abduction's range is mapped onto [this, its maximum]
// (the input's value keeps its place in the range).
constexpr double kGraspThumbAbdDeg = 35;
// A finger also stops where it would reach into the rest of the hand (another finger, the palm)
// deeper than this (or than it did in the open pose), by the runs' penetration measure on the
// mesh at kGraspSelfTess (coarser than the object's: the check runs at every step).
constexpr double kGraspSelfMm = 1.0;
constexpr int kGraspSelfTess = 8;

// What grasps of one profile share (built once per run): the topology at kPenetrationTess (the
// object's placement and contacts), per chain its vertices there (the thumb's with the collar),
// and the penetration model at kGraspSelfTess reduced, per chain, to the pairs of parts that
// involve the chain's body.
struct GraspModel {
  std::shared_ptr<const Topology> topo, self_topo;
  std::array<std::vector<uint32_t>, 5> vertices;
  // Per closing phase p (0..2) and chain: the vertices of its bones past the p-th (phase 0: the
  // whole chain, the thumb's collar included).
  std::array<std::array<std::vector<uint32_t>, 5>, 3> phase_vertices;
  std::array<PenetrationModel, 5> contacts;
};
GraspModel makeGraspModel(const HandProfile& profile, std::shared_ptr<const Topology> topo);

// The grasp of pose `pose` (file units, kNumDofs; changed in place to the closed pose) of a hand
// with `rig` (the profile's or a shaped one) and the profile's limits: the object of `kind` from
// counters seeded by (seed, index), against the hand's mesh on the model's topology
// (kPenetrationTess: the placement's). Each chain's flexion DOFs (a finger's MCP, PIP and DIP;
// the thumb's CMC, MCP and IP) move together from the open pose to their limits
// (coupled limits included), in 16 steps until the chain's vertices come within
// kGraspToleranceMm of the object or reach into the rest of the hand deeper than kGraspSelfMm,
// then by bisection to the last position clear of both (within the tolerance of the object
// when that is what stopped it); all chains advance in one evaluation per step. Deterministic:
// a pure function of its arguments.
SceneObject graspObject(ObjectKind kind, uint64_t seed, size_t index, const HandProfile& profile,
                        const HsRig& rig, const GraspModel& model, float* pose);

} // namespace hs
