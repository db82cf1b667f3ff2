// The palm sheet (HsRig.palm_rule = HS_PALM_SHEET, the default profile; kernels/hand_model.h
// hs_palm_sheet): its layout and cross-sections without grooves between the metacarpals. Joint
// depth, orientation and volume of the whole hand: tests/unit/test_knuckles.cpp.
#include "host/eval/posed_mesh.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/render/section.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

namespace {

const hs::HandProfile& sheetProfile() {
  static const hs::HandProfile prof = hs::loadProfile("default");
  return prof;
}

TEST(PalmSheet, IsTheDefaultProfilesLayout) {
  const hs::HandProfile& prof = sheetProfile();
  ASSERT_EQ(prof.rig.palm_rule, HS_PALM_SHEET);
  EXPECT_GT(prof.rig.forearm_length, 0.0f);
}

// Deepest groove (hs::deepestGroove, 8 mm half-window) of the rest hand's section z = const
// between the index and little knuckles.
double restGroove(const hs::HandProfile& prof, double z) {
  const hs::Topology topo = hs::buildTopology(8, prof.rig);
  const hs::PosedBatch hand = hs::posedMesh(prof, topo, prof.rest.data());
  const hs::MeshView mesh{hand.positions.data(), hand.normals.data(), topo.part_ids.data(),
                          topo.vertex_count,     topo.indices.data(), topo.triangle_count};
  return hs::deepestGroove(hs::crossSection(mesh, z), prof.rig.root[1][0], prof.rig.root[4][0]);
}

// The measure finds the tube palm's grooves between its metacarpal tubes (the `tubes` profile,
// the default before the palm sheet: 2-5 mm), so it can fail.
TEST(PalmSheet, GrooveMeasureSeesTheTubePalmsGrooves) {
  const double groove = restGroove(hs::loadProfile("tubes"), -40.0);
  std::printf("  tubes palm at z = -40: deepest groove %.2f mm\n", groove);
  EXPECT_GT(groove, 1.5);
}

// No grooves deeper than 0.5 mm between the metacarpals. The palm's proximal row (wrist
// to the mid-palm section at z = -38) is rigid and smooth, so the knuckle rings' V at the web
// points stays in the distal row: measured 0.30-0.35 mm at z = -10..-40 and 0.45 at -45; the
// valleys between the knuckles begin from there (0.94 mm at z = -50, 1.9 at -55, 13 to 25 mm
// before the knuckle line), as on a real hand. The planes: the palm from the wrist to 20 mm
// before the most proximal knuckle (the little finger's, z = -67).
TEST(PalmSheet, CrossSectionsHaveNoGroovesBetweenTheMetacarpals) {
  const hs::HandProfile& prof = sheetProfile();
  for (double z : {-10.0, -20.0, -30.0, -40.0, -45.0}) {
    const double groove = restGroove(prof, z);
    std::printf("  sheet palm at z = %.0f: deepest groove %.2f mm\n", z, groove);
    EXPECT_LT(groove, 0.5) << "z = " << z;
  }
}

} // namespace
