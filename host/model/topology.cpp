#include "host/model/topology.h"

#include "host/model/profile.h"
#include "host/util/error.h"

#include <cassert>
#include <string>
#include <utility>

namespace hs {

const std::vector<std::string>& partNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {"background", "palm", "thumb_metacarpal", "thumb_proximal",
                                  "thumb_distal"};
    for (int c = 1; c < HS_NUM_CHAINS; ++c)
      for (const char* b : {"_proximal", "_middle", "_distal"})
        n.push_back(std::string(chainNames()[c]) + b);
    for (const char* region : {"forearm", "thenar", "hypothenar"}) n.push_back(region);
    return n;
  }();
  return names;
}

namespace {

constexpr int kPartForearm = 17, kPartThenar = 18, kPartHypothenar = 19;
// The frame reported for the rigid forearm patches: the middle finger's fixed bone (the axis
// of metacarpal III, the palm's).
constexpr int kPalmFrameBone = 2 * HS_BONES_PER_CHAIN;

const char* boneSuffix(int chain, int b) {
  static const char* thumb[] = {"_thenar", "_metacarpal", "_proximal", "_distal"};
  static const char* finger[] = {"_metacarpal", "_proximal", "_middle", "_distal"};
  return chain == 0 ? thumb[b] : finger[b];
}

int bonePart(int chain, int b) {
  if (b == 0) return 1; // fixed bones form the palm
  return chain == 0 ? 1 + b : 5 + (chain - 1) * 3 + (b - 1);
}

void add(std::vector<PatchInfo>& table, std::string bone, const char* side, int chain,
         int bone_index, int from, int to, int part, int slot, int body) {
  table.push_back({std::move(bone), side, chain, bone_index, from, to, part, slot,
                   hs_patch_collapse(slot), -1, body});
}

// The upper patch's slot, or (side 1) its bottom patch's (kernels/hs_layout.h).
int sideSlot(int upper, int side) {
  return side ? hs_bottom_of(upper) : upper;
}

// Chain c's patches: per bone its upper and bottom patch, the tip cap's and the wrist cap's, at
// the kernel's slots (hs_chain_slot, hs_upper_patch, HS_PATCH_TIP_CAP, HS_PATCH_WRIST_CAP).
// first_bone: 0 (tubes: the fixed bone too) or the first bone that is not palm.
void addChain(std::vector<PatchInfo>& table, int c, int first_bone, bool wrist_cap) {
  const std::string chain = chainNames()[c];
  const int root = hs_chain_root_joint(c);
  for (int b = first_bone; b < HS_BONES_PER_CHAIN; ++b) {
    int from = b == 0 ? 0 : root + b - 1, to = b == 0 ? root : root + b;
    for (int s = 0; s < 2; ++s)
      add(table, chain + boneSuffix(c, b), s ? "bottom" : "upper", c, c * HS_BONES_PER_CHAIN + b,
          from, to, bonePart(c, b), hs_chain_slot(c, sideSlot(hs_upper_patch(b), s)),
          b == 0 ? kPalmBody : c);
  }
  for (int s = 0; s < 2; ++s)
    add(table, chain + "_tip", s ? "bottom" : "upper", c, c * HS_BONES_PER_CHAIN + 3, root + 3,
        root + 3, bonePart(c, 3), hs_chain_slot(c, sideSlot(HS_PATCH_TIP_CAP, s)), c);
  if (wrist_cap)
    for (int s = 0; s < 2; ++s)
      add(table, chain + "_wrist", s ? "bottom" : "upper", c, c * HS_BONES_PER_CHAIN, 0, 0, 1,
          hs_chain_slot(c, sideSlot(HS_PATCH_WRIST_CAP, s)), kPalmBody);
}

std::vector<PatchInfo> patchTable(const HsRig& rig) {
  std::vector<PatchInfo> table;
  if (rig.palm_rule != HS_PALM_SHEET) {
    for (int c = 0; c < HS_NUM_CHAINS; ++c) addChain(table, c, 0, true);
  } else {
    for (int c = 0; c < HS_NUM_CHAINS; ++c) addChain(table, c, c == 0 ? 2 : 1, false);
    // The thumb's second halves (u in [1/2, 1]) of the same patches, in slot order.
    for (size_t p = 0, n = table.size(); p < n; ++p)
      if (table[p].chain == 0) {
        PatchInfo half = table[p];
        half.bone += "_half2";
        // The m-th cut patch's second half (hs_first_half_slot inverts it).
        half.slot = hs_thumb_half(table[p].slot - hs_thumb_cut(0));
        half.collapse = hs_patch_collapse(half.slot);
        table.push_back(half);
      }
    // Palm: the distal row (mid-palm to the knuckles), then the proximal row (wrist to mid).
    for (int row = 0; row < 2; ++row)
      for (int s = 0; s < 2; ++s)
        for (int k = 0; k < 4; ++k) {
          int c = k + 1;
          int part = s == 1 && c == 4 ? kPartHypothenar : 1;
          int slot = row == 0 ? (s ? HS_PALM_FRONT : HS_PALM_BACK) + k
                              : (s ? HS_PALM_PROX_FRONT : HS_PALM_PROX_BACK) + k;
          add(table, std::string(row == 0 ? "palm_" : "palm_proximal_") + chainNames()[c],
              s ? "bottom" : "upper", c, c * HS_BONES_PER_CHAIN, 0, hs_chain_root_joint(c), part,
              slot, kPalmBody);
        }
    for (int h = 0; h < 2; ++h) {
      const char* name = h == 0 ? "thumb_collar_proximal" : "thumb_collar_distal";
      add(table, name, "upper", 0, 1, 0, 2, 2, hs_collar_upper(h), kPalmBody);
      add(table, name, "bottom", 0, 1, 0, 2, kPartThenar, hs_bottom_of(hs_collar_upper(h)),
          kPalmBody);
    }
    const bool forearm = rig.forearm_length > 0.0f;
    const int end_part = forearm ? kPartForearm : 1;
    for (int m = 0; m < 8; ++m) {
      const char* side = m < 4 ? "upper" : "bottom";
      if (forearm)
        add(table, "forearm", side, 2, kPalmFrameBone, 0, 0, kPartForearm, HS_FOREARM + m,
            kPalmBody);
    }
    for (int m = 0; m < 8; ++m)
      add(table, "forearm_end", m < 4 ? "upper" : "bottom", 2, kPalmFrameBone, 0, 0, end_part,
          HS_PALM_DOME + m, kPalmBody);
  }
  // Apex groups: a cap pair (upper, then bottom; the thumb's tip: both halves too) or the whole
  // dome share one apex vertex, the group's first patch's.
  auto group = [](int slot) {
    slot = hs_first_half_slot(slot); // the thumb's second halves: their first halves' group
    return slot >= HS_PALM_DOME ? -1 : slot / 2; // the forearm's end dome, or a cap pair
  };
  for (size_t p = 0; p < table.size(); ++p) {
    if (table[p].collapse == HS_COLLAPSE_NONE) continue;
    size_t first = 0;
    while (table[first].collapse == HS_COLLAPSE_NONE ||
           group(table[first].slot) != group(table[p].slot))
      ++first;
    table[p].apex = int(first);
  }
  return table;
}

} // namespace

uint32_t forearmPartId() {
  return uint32_t(kPartForearm);
}

Topology buildTopology(int tess, const HsRig& rig) {
  assert(tess >= kMinTess && tess <= kMaxTess);
  Topology topo;
  topo.tess = tess;
  topo.grid = tess + 1;
  topo.palm_rule = rig.palm_rule;
  topo.patches = patchTable(rig);
  const size_t g = size_t(topo.grid), per_patch = g * g, patches = topo.patches.size();
  topo.vertex_count = patches * per_patch;

  topo.basis.resize(g * 4);
  topo.dbasis.resize(g * 4);
  hs_basis_table(tess, topo.basis.data(), topo.dbasis.data());

  topo.part_ids.resize(topo.vertex_count);
  for (size_t p = 0; p < patches; ++p)
    for (size_t k = 0; k < per_patch; ++k)
      topo.part_ids[p * per_patch + k] = uint8_t(topo.patches[p].part);

  topo.indices.reserve(patches * size_t(tess) * tess * 6);
  for (size_t p = 0; p < patches; ++p) {
    const PatchInfo& info = topo.patches[p];
    const int apex_row = info.collapse == HS_COLLAPSE_V0 ? 0 : tess;
    // The apex is one vertex: the first sample on the apex row of the group's first patch.
    const size_t first = info.apex < 0 ? p : size_t(info.apex);
    const int first_row = topo.patches[first].collapse == HS_COLLAPSE_V0 ? 0 : tess;
    const uint32_t apex = uint32_t(first * per_patch + size_t(first_row) * g);
    auto vid = [&](int a, int b) {
      if (info.collapse != HS_COLLAPSE_NONE && a == apex_row) return apex;
      return uint32_t(p * per_patch + size_t(a) * g + size_t(b));
    };
    for (int a = 0; a < tess; ++a)
      for (int b = 0; b < tess; ++b) {
        uint32_t v00 = vid(a, b), v01 = vid(a, b + 1), v11 = vid(a + 1, b + 1), v10 = vid(a + 1, b);
        if (v00 != v01) topo.indices.insert(topo.indices.end(), {v00, v01, v11});
        if (v11 != v10) topo.indices.insert(topo.indices.end(), {v00, v11, v10});
      }
  }
  topo.triangle_count = topo.indices.size() / 3;
  // A left hand is the right one mirrored in x, which turns every triangle inside out: its
  // index buffer swaps two corners so the winding again says "outward".
  topo.indices_mirrored = topo.indices;
  for (size_t t = 0; t < topo.triangle_count; ++t)
    std::swap(topo.indices_mirrored[t * 3 + 1], topo.indices_mirrored[t * 3 + 2]);
  return topo;
}

void checkTess(int tess) {
  if (tess < kMinTess || tess > kMaxTess)
    throw Error("tessellation " + std::to_string(tess) + " outside " + std::to_string(kMinTess) +
                ".." + std::to_string(kMaxTess));
}

SharedTopology buildSharedTopology(int tess, const HsRig& rig) {
  return std::make_shared<const Topology>(buildTopology(tess, rig));
}

} // namespace hs
