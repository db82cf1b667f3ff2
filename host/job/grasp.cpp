#include "host/job/grasp.h"

#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"

#include <algorithm>
#include <array>
#include <limits>
#include <string>
#include <vector>

namespace hs {

namespace {

constexpr int kChains = 5; // thumb, index, middle, ring, little
constexpr int kCoarseSteps = 16;
constexpr int kBisections = 12;

// The flexion DOFs a chain closes with, proximal first.
std::array<int, 3> closingDofs(int chain) {
  static const char* const names[kChains] = {"thumb", "index", "middle", "ring", "little"};
  const std::string n = names[chain];
  if (chain == 0)
    return {findDof(n + "_cmc_flex"), findDof(n + "_mcp_flex"), findDof(n + "_ip_flex")};
  return {findDof(n + "_mcp_flex"), findDof(n + "_pip_flex"), findDof(n + "_dip_flex")};
}

float clampTo(const DofLimit& lim, double v) {
  return float(std::min<double>(lim.hi, std::max<double>(lim.lo, v)));
}

} // namespace

// Per chain: its vertices on the topology (its body's; the thumb's with the collar, which moves
// with it), and the penetration model of the pairs of parts with one in the chain's body.
GraspModel makeGraspModel(const HandProfile& profile, std::shared_ptr<const Topology> topo_ptr) {
  const Topology& topo = *topo_ptr;
  const std::vector<std::string>& parts = partNames();
  const auto collar_part = [&](int part) {
    return parts[size_t(part)] == "thumb_metacarpal" || parts[size_t(part)] == "thenar";
  };
  GraspModel out;
  out.topo = topo_ptr;
  const size_t per_patch = size_t(topo.grid) * size_t(topo.grid);
  for (size_t p = 0; p < topo.patches.size(); ++p) {
    const PatchInfo& info = topo.patches[p];
    int chain = info.body < kChains ? info.body : -1;
    if (chain < 0 && collar_part(info.part)) chain = 0;
    if (chain < 0) continue;
    // The bone along the chain (1..3; the collar, the thumb's metacarpal in the palm: 1).
    const int bone = info.body == chain ? std::max(1, info.bone_index % HS_BONES_PER_CHAIN) : 1;
    for (size_t v = 0; v < per_patch; ++v) {
      const uint32_t id = uint32_t(p * per_patch + v);
      out.vertices[size_t(chain)].push_back(id);
      for (int phase = 0; phase < bone; ++phase)
        out.phase_vertices[size_t(phase)][size_t(chain)].push_back(id);
    }
  }
  out.self_topo = buildSharedTopology(kGraspSelfTess, profile.rig);
  const PosedBatch rest = posedMesh(profile, *out.self_topo, profile.rest.data());
  const PenetrationModel model = makePenetrationModel(*out.self_topo, rest.positions.data());
  const size_t n = model.parts.size();
  for (int c = 0; c < kChains; ++c) {
    PenetrationModel& m = out.contacts[size_t(c)];
    m = model;
    for (size_t a = 0; a < n; ++a)
      for (size_t b = 0; b < n; ++b)
        if (m.parts[a].body != c && m.parts[b].body != c) m.candidates[a * n + b].clear();
  }
  return out;
}

namespace {

struct Nearest {
  double distance = std::numeric_limits<double>::infinity();
  uint32_t vertex = 0;
};

Nearest nearestTo(const SceneObject& o, const float* positions, const std::vector<uint32_t>& vs) {
  Nearest n;
  for (uint32_t v : vs) {
    const double p[3] = {positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]};
    const double d = o.signedDistance(p);
    if (d < n.distance) n = {d, v};
  }
  return n;
}

} // namespace

SceneObject graspObject(ObjectKind kind, uint64_t seed, size_t index, const HandProfile& profile,
                        const HsRig& rig, const GraspModel& model, float* pose) {
  const Topology& topo = *model.topo;
  // Open the hand.
  std::array<std::array<int, 3>, kChains> dofs;
  for (int c = 0; c < kChains; ++c) dofs[size_t(c)] = closingDofs(c);
  {
    // The thumb opposed: its CMC abduction's range mapped onto [kGraspThumbAbdDeg, its maximum].
    const int abd = findDof("thumb_cmc_abd");
    const DofLimit lim = limitInPose(profile, abd, pose);
    const double lo = std::min<double>(kGraspThumbAbdDeg, lim.hi);
    const double f = lim.hi > lim.lo ? (double(pose[abd]) - lim.lo) / (double(lim.hi) - lim.lo) : 1;
    pose[abd] = clampTo(lim, lo + f * (double(lim.hi) - lo));
  }
  for (int c = 0; c < kChains; ++c)
    for (int j = 0; j < 3; ++j) {
      const int d = dofs[size_t(c)][size_t(j)];
      pose[d] = clampTo(limitInPose(profile, d, pose), kGraspOpenFraction * pose[d]);
    }
  std::array<std::array<float, 3>, kChains> closed{};
  {
    std::vector<float> full(pose, pose + kNumDofs);
    for (int c = 0; c < kChains; ++c)
      for (int j = 0; j < 3; ++j) {
        const int d = dofs[size_t(c)][size_t(j)];
        full[size_t(d)] = limitInPose(profile, d, full.data()).hi; // proximal first: coupled ones
        closed[size_t(c)][size_t(j)] = std::max(pose[d], full[size_t(d)]);
      }
  }
  const std::array<std::vector<uint32_t>, kChains>& chains = model.vertices;
  PosedBatch hand = posedMesh(rig, topo, pose);
  SceneObject o =
      placeObject(kind, seed, index, hand.positionsOf(0, topo), topo.vertex_count, hand.jointsOf(0),
                  /*grasp=*/true);
  o.grasp = true;

  // How deep the chain reaches into the rest of the hand; its limit: kGraspSelfMm, or the open
  // pose's when that was deeper already.
  PosedBatch coarse = posedMesh(rig, *model.self_topo, pose); // the hand at kGraspSelfTess
  auto selfDepth = [&](int c) {
    return measurePenetration(model.contacts[size_t(c)], coarse.positions.data()).depth_mm;
  };
  std::array<double, kChains> self_limit{};
  for (int c = 0; c < kChains; ++c) self_limit[size_t(c)] = std::max(kGraspSelfMm, selfDepth(c));
  auto evaluate = [&]() {
    hand = posedMesh(rig, topo, pose);
    coarse = posedMesh(rig, *model.self_topo, pose);
  };

  // Three phases, as a hand wraps an object: all three joints of every chain together, then the
  // two distal ones of each (its first bone stays where phase 0 left it), then the last one. In
  // phase p a chain's joints j >= p move from where they are toward their limits and its bones
  // past the p-th are measured (the thumb's collar with phase 0).
  for (int phase = 0; phase < 3; ++phase) {
    std::array<std::array<float, 3>, kChains> start{};
    for (int c = 0; c < kChains; ++c)
      for (int j = 0; j < 3; ++j) start[size_t(c)][size_t(j)] = pose[dofs[size_t(c)][size_t(j)]];
    // Chain c at s in [0, 1] of this phase's path, each DOF within its limits in the pose so far.
    auto setChain = [&](int c, double s) {
      for (int j = phase; j < 3; ++j) {
        const int d = dofs[size_t(c)][size_t(j)];
        const double v = start[size_t(c)][size_t(j)] +
                         s * (double(closed[size_t(c)][size_t(j)]) - start[size_t(c)][size_t(j)]);
        pose[d] = clampTo(limitInPose(profile, d, pose), v);
      }
    };
    const auto& measured = model.phase_vertices[size_t(phase)];
    // Past the contact: into the object, or into the hand beyond the chain's limit.
    auto blocked = [&](int c, const Nearest& n) {
      return n.distance < 0 || selfDepth(c) > self_limit[size_t(c)];
    };
    enum State { kOpen, kBracket, kDone };
    std::array<State, kChains> state;
    std::array<double, kChains> lo{}, hi{}, at{};
    for (int c = 0; c < kChains; ++c) {
      // A chain already touching with the bones this phase moves stays.
      const Nearest n = nearestTo(o, hand.positionsOf(0, topo), measured[size_t(c)]);
      state[size_t(c)] = n.distance <= kGraspToleranceMm ? kDone : kOpen;
    }
    // Coarse steps: every open chain one step further.
    for (int k = 1; k <= kCoarseSteps; ++k) {
      bool any = false;
      for (int c = 0; c < kChains; ++c)
        if (state[size_t(c)] == kOpen) setChain(c, double(k) / kCoarseSteps), any = true;
      if (!any) break;
      evaluate();
      for (int c = 0; c < kChains; ++c) {
        if (state[size_t(c)] != kOpen) continue;
        const Nearest n = nearestTo(o, hand.positionsOf(0, topo), measured[size_t(c)]);
        const double s = double(k) / kCoarseSteps;
        if (blocked(c, n)) {
          state[size_t(c)] = kBracket, lo[size_t(c)] = s - 1.0 / kCoarseSteps, hi[size_t(c)] = s;
          setChain(c, lo[size_t(c)]); // back to the last step clear of both
        } else {
          at[size_t(c)] = s;
          if (n.distance <= kGraspToleranceMm || k == kCoarseSteps) state[size_t(c)] = kDone;
        }
      }
    }
    // Bisection of every bracket at once: each chain at its bracket's middle.
    for (int it = 0; it < kBisections; ++it) {
      bool any = false;
      for (int c = 0; c < kChains; ++c)
        if (state[size_t(c)] == kBracket)
          setChain(c, 0.5 * (lo[size_t(c)] + hi[size_t(c)])), any = true;
      if (!any) break;
      evaluate();
      for (int c = 0; c < kChains; ++c) {
        if (state[size_t(c)] != kBracket) continue;
        const double mid = 0.5 * (lo[size_t(c)] + hi[size_t(c)]);
        const Nearest n = nearestTo(o, hand.positionsOf(0, topo), measured[size_t(c)]);
        if (blocked(c, n)) {
          hi[size_t(c)] = mid;
        } else {
          lo[size_t(c)] = mid;
          at[size_t(c)] = mid;
          if (n.distance <= kGraspToleranceMm) state[size_t(c)] = kDone;
        }
      }
    }
    // Every chain at its accepted s (clear of the object and the hand) for the next phase.
    for (int c = 0; c < kChains; ++c)
      if (state[size_t(c)] != kDone || at[size_t(c)] > 0) setChain(c, at[size_t(c)]);
    evaluate();
  }
  // The contacts, from the closed pose.
  const float* positions = hand.positionsOf(0, topo);
  for (int c = 0; c < kChains; ++c) {
    const Nearest n = nearestTo(o, positions, chains[size_t(c)]);
    o.gap_mm[c] = n.distance;
    o.touching[c] = n.distance <= kGraspToleranceMm;
    for (int x = 0; x < 3; ++x) o.contact[c][x] = positions[3 * n.vertex + x];
  }
  return o;
}

} // namespace hs
