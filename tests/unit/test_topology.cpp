// The topology of the tessellated hand (host/model/topology.h): patch, vertex and triangle
// counts per layout and tessellation, counted by hand, and the part id of every vertex.
#include "host/model/profile.h"
#include "host/model/topology.h"

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>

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

} // namespace
