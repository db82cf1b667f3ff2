// The topology of the tessellated hand (host/model/topology.h): patch, vertex and triangle
// counts per layout and tessellation, counted by hand, and the part id of every vertex.
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "kernels/hand_model.h"

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>

namespace {

TEST(Topology, CountsAndPartIds) {
  // Counted by hand from the layouts (kernels/hand_model.h, host/model/topology.h):
  //   tubes (paper, tubes): 5 chains x (4 bones + tip cap + wrist cap) x 2 = 60 patches, 20 apex
  //   rows; sheet (default): 4 fingers x (3 bones + tip) x 2 + thumb (2 bones + tip) x 2 x 2
  //   halves + 2 palm rows x 8 columns + 4 collar + 8 forearm + 8 dome = 80 patches, 8 finger
  //   tip-cap + 4 thumb tip-cap + 8 dome apex rows = 20; sheet without a forearm: 72 patches.
  // A quad gives 2 triangles, less the degenerate one on an apex row.
  hs::HandProfile no_forearm = hs::loadProfile("default");
  no_forearm.rig.forearm_length = 0.0f;
  const hs::HandProfile paper = hs::loadProfile("paper"), tubes = hs::loadProfile("tubes"),
                        sheet = hs::loadProfile("default");
  const struct {
    const HsRig* rig;
    size_t patches, apex_rows;
  } cases[] = {
      {&paper.rig, 60, 20}, {&tubes.rig, 60, 20}, {&sheet.rig, 80, 20}, {&no_forearm.rig, 72, 20}};
  for (const auto& c : cases)
    for (int tess : {2, 3, 8, 16}) {
      hs::Topology topo = hs::buildTopology(tess, *c.rig);
      size_t g = size_t(tess) + 1, t = size_t(tess);
      EXPECT_EQ(topo.patches.size(), c.patches);
      EXPECT_EQ(topo.vertex_count, c.patches * g * g);
      EXPECT_EQ(topo.triangle_count, 2 * c.patches * t * t - c.apex_rows * t);
      for (uint32_t i : topo.indices) EXPECT_LT(i, topo.vertex_count);
      EXPECT_EQ(topo.part_ids.size(), topo.vertex_count);
      for (uint8_t p : topo.part_ids) {
        EXPECT_GE(p, 1);
        EXPECT_LT(p, hs::partNames().size());
      }
    }
}

// The patch table's slots are the kernel's named slots (kernels/hs_layout.h): each slot at
// most once and inside the nets; a bone's, cap's or collar half's bottom is hs_bottom_of its
// upper patch; a bone's patches
// are hs_chain_slot(chain, hs_upper_patch(b)) and its bottom; the thumb's second halves are
// hs_thumb_half of their first halves' cut index; collapse as hs_patch_collapse says.
TEST(Topology, SlotsAreTheKernelsNamedSlots) {
  for (const char* profile : {"default", "paper", "tubes"}) {
    SCOPED_TRACE(profile);
    const hs::Topology topo = hs::buildTopology(4, hs::loadProfile(profile).rig);
    std::map<int, const hs::PatchInfo*> by_slot;
    for (const hs::PatchInfo& p : topo.patches) {
      ASSERT_GE(p.slot, 0);
      ASSERT_LT(p.slot, HS_NUM_PATCHES);
      EXPECT_TRUE(by_slot.emplace(p.slot, &p).second) << "slot " << p.slot << " twice";
      EXPECT_EQ(p.collapse, hs_patch_collapse(p.slot)) << p.bone;
    }
    for (const hs::PatchInfo& p : topo.patches) {
      const bool half2 = p.bone.size() > 6 && p.bone.compare(p.bone.size() - 6, 6, "_half2") == 0;
      const bool collar = p.slot >= HS_COLLAR && p.slot < HS_COLLAR + 4;
      if (std::string(p.side) == "upper" && !half2 && (p.slot < HS_PALM_BACK || collar)) {
        // Bones, caps and collar halves: the bottom patch follows (the palm's rows are columns
        // of a sheet: HS_PALM_BACK + k over HS_PALM_FRONT + k).
        auto bottom = by_slot.find(hs_bottom_of(p.slot));
        ASSERT_NE(bottom, by_slot.end()) << p.bone;
        EXPECT_EQ(bottom->second->bone, p.bone);
        EXPECT_STREQ(bottom->second->side, "bottom");
      }
      const int b = p.bone_index - p.chain * HS_BONES_PER_CHAIN;
      const bool bone_patch = p.slot < HS_PALM_BACK && !half2 && p.from != p.to &&
                              p.bone.find("_wrist") == std::string::npos;
      if (bone_patch) {
        const int upper = hs_chain_slot(p.chain, hs_upper_patch(b));
        EXPECT_EQ(p.slot, std::string(p.side) == "upper" ? upper : hs_bottom_of(upper)) << p.bone;
      }
      if (half2) {
        const int first = hs_first_half_slot(p.slot);
        ASSERT_NE(by_slot.count(first), 0u) << p.bone;
        EXPECT_EQ(by_slot[first]->bone + "_half2", p.bone);
        EXPECT_EQ(p.slot, hs_thumb_half(first - hs_thumb_cut(0)));
      }
    }
  }
}

} // namespace
