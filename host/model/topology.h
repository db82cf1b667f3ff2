// handsynth: the fixed topology of a run: patch table, (u,v) grid, triangle index buffer,
// per-vertex part ids and the Bernstein basis tables. Built once per run, shared by all poses.
#pragma once

#include "kernels/hand_model.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hs {

// One evaluated NURBS patch of the hand. Which control-net slots are evaluated depends on the
// profile's palm rule: HS_PALM_TUBES evaluates the 60 chain slots (each chain's fixed bone as a
// tube with a wrist dome); HS_PALM_SHEET the chains' movable bones and tips (the thumb's from
// its proximal bone), the palm sheet's distal and proximal rows, the thumb's collar (two
// halves), the forearm (when the profile has one), the end dome, then the second halves of the
// thumb's cut patches (kernels/hand_model.h hs_palm_sheet).
struct PatchInfo {
  std::string bone; // e.g. "index_proximal", "thumb_tip" (cap), "little_wrist" (cap)
  const char* side; // "upper" (dorsal, MODEL's H) or "bottom" (palmar, MODEL's D)
  int chain;        // 0 thumb .. 4 little (the forearm and its dome: 2, the palm's frame)
  int bone_index;   // skeleton bone whose frame the patch uses (chain * 4 + b; the forearm: the
                    // middle finger's fixed bone)
  int from, to;     // joint indices (MediaPipe order) the patch spans; caps: from == to
  int part;         // part id, see partNames()
  int slot;         // control-net slot (kernels/hand_model.h: chains, then the palm sheet's)
  int collapse;     // HS_COLLAPSE_*: which grid row is a single point (cap apex)
  int apex;         // collapsed patches: the patch (index into Topology::patches) whose apex
                    // vertex stands for the whole apex (a cap pair, the 8 dome patches)
  int body;         // rigid-ish body for contact tests: 0..4 the chain's movable part (its
                    // moving bones and tip cap), kPalmBody for the palm (and wrist/forearm)
};

// Bodies of PatchInfo::body: the five chains' movable parts, then the palm.
constexpr int kPalmBody = HS_NUM_CHAINS;
constexpr int kNumBodies = HS_NUM_CHAINS + 1;

// Part ids: 0 background, 1 palm, then one per movable bone (2-16), then 17 forearm, 18 thenar,
// 19 hypothenar (the palm sheet's regions). Index = id.
const std::vector<std::string>& partNames();
// The forearm's part id (17): the boxes and the previews' depth ramp leave it out.
uint32_t forearmPartId();
// A second hand's part ids in the part maps (`generate --hands 2`): its own plus this.
constexpr uint32_t kSecondHandPartOffset = 32;

struct Topology {
  int tess = 0;            // T: quads per patch side
  int grid = 0;            // T + 1 samples per side
  float palm_rule = 0;     // HsRig::palm_rule it was built for
  size_t vertex_count = 0; // patches.size() * grid^2; vertex (p, a, b) = p*grid^2 + a*grid + b,
                           // a = v row, b = u column, p = index into patches
  size_t triangle_count = 0;
  std::vector<PatchInfo> patches;
  std::vector<uint32_t> indices;          // 3 per triangle, counter-clockwise seen from outside
  std::vector<uint32_t> indices_mirrored; // the same triangles wound the other way: a left hand
  std::vector<uint8_t> part_ids;          // per vertex
  std::vector<float> basis, dbasis;       // (T+1) x 4 each, from hs_basis_table

  // Index into patches of control-net slot `slot`, or -1 when the slot is not evaluated.
  int patchOfSlot(int slot) const {
    for (size_t p = 0; p < patches.size(); ++p)
      if (patches[p].slot == slot) return int(p);
    return -1;
  }
};

constexpr int kMinTess = 2; // T = 1 makes upper and bottom patches the same flat quad
constexpr int kMaxTess = 64;
// Throws hs::Error unless kMinTess <= tess <= kMaxTess.
void checkTess(int tess);
constexpr int kDefaultTess = 8;

// Build the topology for tessellation T (kMinTess..kMaxTess; asserts otherwise) and the rig's
// palm rule and forearm (a run's topology follows its profile).
// Triangles of each grid quad (a,b): (a,b)-(a,b+1)-(a+1,b+1) and (a,b)-(a+1,b+1)-(a+1,b), which
// is counter-clockwise about d/du x d/dv. At a collapsed row the degenerate triangle of each
// quad is dropped and every apex sample is replaced by one vertex (the upper cap's), so the
// merged mesh of each chain is a closed 2-manifold.
Topology buildTopology(int tess, const HsRig& rig);

// A run's topology is built once and shared, read-only, by everything that reads it (the
// evaluator, the sinks' run context, the front end), as OpenSubdiv's evaluators share one
// set of device tables: no part holds a copy.
using SharedTopology = std::shared_ptr<const Topology>;
SharedTopology buildSharedTopology(int tess, const HsRig& rig);
// A handle on `topo` that does not own it (no copy): for an evaluator that lives only while the
// caller keeps `topo` (posedMesh's, tests').
inline SharedTopology borrowTopology(const Topology& topo) {
  return SharedTopology(SharedTopology(), &topo);
}

} // namespace hs
