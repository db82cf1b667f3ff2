// The default profile's knuckles (ball joints, kernels/hand_model.h hs_join_ball, on the palm
// sheet): over sweeps of every joint through its whole range, each joint centre stays well under
// the skin of the whole hand (one closed surface), no normal points inward nor any triangle
// flips, here and in every bundled pose, and a finger bent to its limits keeps its volume. The
// `paper` profile keeps MODEL section 6's join; the same hand with that join is what these tests'
// figures are compared with (docs/hand-model.md).
#include "host/eval/posed_mesh.h"
#include "host/job/pipeline.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/pose_io.h"
#include "host/poses/sampler.h"
#include "host/render/penetration.h"
#include "tests/hand_geometry_support.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace {

using hs_test::checkNormals;
using hs_test::D3;
using hs_test::flexDof;
using hs_test::jointHalfThickness;
using hs_test::jointInHand;
using hs_test::JointReport;
using hs_test::loadD3;
using hs_test::meshVolume;
using hs_test::NormalReport;
using hs_test::sweepJoints;

// The default profile with MODEL section 6's join instead of its ball joints: what the ball
// joints improve on.
hs::HandProfile withPaperJoins(hs::HandProfile prof) {
  prof.rig.joint_rule = HS_JOINT_PAPER;
  return prof;
}

// The documented fractions (docs/hand-model.md): a joint centre lies at least this fraction of
// the local half-thickness under the skin, at any bend within the default profile's limits.
constexpr double kMinDepthFraction = 0.8; // measured: at least 0.83
// The thumb's CMC sits at the base of the thenar, where the collar meets the palm: measured 0.45.
constexpr double kMinThumbCmcDepthFraction = 0.4;
constexpr int kThumbCmcJoint = 1;

TEST(Knuckles, JointCentresStayInsideTheSkinOverFullSweeps) {
  const hs::HandProfile& prof = hs_test::defaultProfile();
  const hs::Topology topo = hs::buildTopology(8, prof.rig);
  double worst_fraction = 1e9;
  std::string worst;
  sweepJoints(prof, [&](int c, int b, double angle, const std::vector<float>& pose) {
    const hs::PosedBatch hand = hs::posedMesh(prof, topo, pose.data());
    const int joint = hs_chain_root_joint(c) + (b - 1);
    const JointReport r = jointInHand(topo, hand, joint);
    const double fraction = r.depth / jointHalfThickness(prof, c, b);
    const std::string what = flexDof(c, b) + " = " + std::to_string(angle) + " deg: joint " +
                             std::to_string(joint) + " depth " + std::to_string(r.depth) + " mm (" +
                             std::to_string(fraction) + " of the half-thickness)";
    EXPECT_NEAR(r.winding, 1.0, 1e-3) << what << ", winding number " << r.winding;
    EXPECT_GE(fraction, joint == kThumbCmcJoint ? kMinThumbCmcDepthFraction : kMinDepthFraction)
        << what;
    if (joint != kThumbCmcJoint && fraction < worst_fraction)
      worst_fraction = fraction, worst = what;
  });
  RecordProperty("worst_joint_depth", worst);
  std::printf("  shallowest joint centre (thumb CMC aside): %s\n", worst.c_str());
}

// The same sweeps with MODEL section 6's join on the same hand: joint centres leave the skin
// (winding number 0) at strong bends. This is what the ball joints fix; it also shows that the
// measure above can fail.
TEST(Knuckles, PaperJoinsLetJointCentresLeaveTheSkin) {
  const hs::HandProfile paper = withPaperJoins(hs_test::defaultProfile());
  const hs::Topology topo = hs::buildTopology(8, paper.rig);
  size_t outside = 0, sweeps = 0;
  sweepJoints(paper, [&](int c, int b, double, const std::vector<float>& pose) {
    const hs::PosedBatch hand = hs::posedMesh(paper, topo, pose.data());
    const JointReport r = jointInHand(topo, hand, hs_chain_root_joint(c) + (b - 1));
    outside += r.winding < 0.5;
    ++sweeps;
  });
  std::printf("  paper joins: %zu of %zu swept poses have the swept joint outside the skin\n",
              outside, sweeps);
  EXPECT_GT(outside, 0u);
}

// Over the sweep poses the program accepts (interpenetration within the sampler's allowance,
// measured as the runs measure it): a joint swept alone to its limit can press one part of the
// hand into another (the thumb flexed fully without abduction presses its collar 3 mm into the
// palm), and no sampled or bundled pose is such a pose. The poses left out are counted.
TEST(Knuckles, NoInwardNormalsOrFlippedTrianglesOverFullSweeps) {
  const hs::HandProfile& prof = hs_test::defaultProfile();
  const std::shared_ptr<const hs::HandPenetrationModel> measure = hs::handPenetrationModel(prof);
  const double allowance = hs::SamplerOptions{}.max_penetration_mm;
  for (int tess : {4, 8}) {
    const hs::Topology topo = hs::buildTopology(tess, prof.rig);
    size_t checked = 0, pressed = 0;
    sweepJoints(prof, [&](int c, int b, double angle, const std::vector<float>& pose) {
      const hs::PosedBatch fine = hs::posedMesh(prof, *measure->topo, pose.data());
      if (hs::measurePenetration(measure->model, fine.positions.data()).depth_mm > allowance) {
        ++pressed;
        return;
      }
      ++checked;
      const NormalReport r = checkNormals(topo, hs::posedMesh(prof, topo, pose.data()));
      EXPECT_EQ(r.inward_vertices, 0u)
          << "T " << tess << " " << flexDof(c, b) << " = " << angle << " deg (chain " << c << ")";
      EXPECT_EQ(r.flipped_triangles, 0u)
          << "T " << tess << " " << flexDof(c, b) << " = " << angle << " deg (chain " << c << ")";
    });
    std::printf("  T = %d: %zu sweep poses checked, %zu pressed beyond %.1f mm left out\n", tess,
                checked, pressed, allowance);
    EXPECT_GT(checked, 20 * pressed);
  }
}

TEST(Knuckles, NoInwardNormalsOrFlippedTrianglesInTheBundledPoses) {
  const hs::HandProfile& prof = hs_test::defaultProfile();
  const hs::Topology topo = hs::buildTopology(8, prof.rig);
  const hs::PoseBatch poses = hs::readPoses(hs_test::dataFile("poses.csv"), prof);
  ASSERT_EQ(poses.count, 1000u);
  std::unique_ptr<hs::Evaluator> eval = hs::makeTbbEvaluator(hs::borrowTopology(topo));
  hs::PosedBatch hands;
  hs::evaluatePoses(hands, *eval, prof.rig, poses.values.data(), poses.count);
  size_t bad_poses = 0;
  for (size_t i = 0; i < poses.count; ++i) {
    hs::PosedBatch one;
    one.positions.assign(hands.positionsOf(i, topo),
                         hands.positionsOf(i, topo) + topo.vertex_count * 3);
    one.normals.assign(hands.normalsOf(i, topo), hands.normalsOf(i, topo) + topo.vertex_count * 3);
    const NormalReport r = checkNormals(topo, one);
    if (r.inward_vertices || r.flipped_triangles) {
      if (bad_poses++ < 5)
        ADD_FAILURE() << "pose " << i << ": " << r.inward_vertices << " inward normals, "
                      << r.flipped_triangles << " flipped triangles";
    }
  }
  EXPECT_EQ(bad_poses, 0u);
}

// Volume of a chain's movable part: its patches beyond the knuckle ring where it leaves the palm
// (the fingers' MCP, the thumb's MCP: the thumb's metacarpal is the palm's collar), closed by
// the cone to that joint's centre, mm^3.
double movableVolume(const hs::Topology& topo, const hs::PosedBatch& hand, int c) {
  const int first_bone = c == 0 ? 2 : 1;
  const D3 apex = loadD3(hand.jointsOf(0) + (hs_chain_root_joint(c) + first_bone - 1) * 3);
  const size_t per_patch = size_t(topo.grid) * size_t(topo.grid);
  double volume = 0;
  for (size_t t = 0; t < topo.triangle_count; ++t) {
    const uint32_t* v = &topo.indices[t * 3];
    const int slot = hs_first_half_slot(topo.patches[v[0] / per_patch].slot);
    if (slot >= HS_PALM_BACK || slot / HS_PATCHES_PER_CHAIN != c) continue;
    const int local = slot % HS_PATCHES_PER_CHAIN;
    if (local < 2 * first_bone || local >= HS_PATCH_WRIST_CAP) continue; // bones, tip cap
    const D3 a = loadD3(&hand.positions[v[0] * 3]) - apex,
             b = loadD3(&hand.positions[v[1] * 3]) - apex,
             d = loadD3(&hand.positions[v[2] * 3]) - apex;
    volume += dot(a, cross(b, d)) / 6.0;
  }
  return volume;
}

// A finger with every joint at its upper limit (a fist) against straight: the change of the whole
// hand's enclosed volume (the finger, its knuckle and the palm around it) relative to the
// finger's own volume straight. The ball joints keep it within 3% (measured -0.8 to +1.6%); the
// same hand with the paper's midpoint join loses several times more. Single joints and the
// thumb change more (docs/limitations.md: an MCP bent alone to 90 deg loses 10-14% of
// its finger, the thumb's MCP and IP bent together gain 13%); printed here.
TEST(Knuckles, FingersKeepTheirVolumeWhenBent) {
  const hs::HandProfile& ball = hs_test::defaultProfile();
  const hs::HandProfile paper = withPaperJoins(ball);
  const hs::Topology topo = hs::buildTopology(16, ball.rig);
  for (int c = 1; c < 5; ++c) {
    double ratio[2];
    for (int rule = 0; rule < 2; ++rule) {
      const hs::HandProfile& prof = rule == 0 ? ball : paper;
      std::vector<float> straight(prof.rest.begin(), prof.rest.end()), bent = straight;
      for (int b = 1; b <= 3; ++b) {
        const size_t dof = size_t(hs::findDof(flexDof(c, b)));
        straight[dof] = 0;
        bent[dof] = prof.limits[dof].hi;
      }
      const hs::PosedBatch s = hs::posedMesh(prof, topo, straight.data());
      const hs::PosedBatch f = hs::posedMesh(prof, topo, bent.data());
      const double finger = movableVolume(topo, s, c);
      const double change = meshVolume(topo, f) - meshVolume(topo, s);
      std::printf("  %s, %s joints: %.1f cm^3 straight, hand %+.2f cm^3 bent to the limits "
                  "(%.3fx)\n",
                  hs_test::kChainNames[c], rule == 0 ? "ball" : "paper", finger / 1000,
                  change / 1000, (finger + change) / finger);
      EXPECT_GT(finger, 0);
      ratio[rule] = (finger + change) / finger;
    }
    EXPECT_NEAR(ratio[0], 1.0, 0.03) << hs_test::kChainNames[c];
    EXPECT_GT(std::fabs(1.0 - ratio[1]), 3 * std::fabs(1.0 - ratio[0])) << hs_test::kChainNames[c];
  }
  // The measurements of the README's limitation: each joint alone, and the thumb's MCP + IP.
  const hs::HandProfile& prof = ball;
  for (int c = 0; c < 5; ++c) {
    std::vector<float> straight(prof.rest.begin(), prof.rest.end());
    for (int b = 1; b <= 3; ++b) straight[size_t(hs::findDof(flexDof(c, b)))] = 0;
    const hs::PosedBatch s = hs::posedMesh(prof, topo, straight.data());
    const double finger = movableVolume(topo, s, c), v0 = meshVolume(topo, s);
    std::printf("  %s (%.1f cm^3), hand volume change with one joint at its limit:",
                hs_test::kChainNames[c], finger / 1000);
    for (int b = 1; b <= 3 + (c == 0); ++b) {
      std::vector<float> bent = straight;
      for (int k = b == 4 ? 2 : b; k <= (b == 4 ? 3 : b); ++k) {
        const size_t dof = size_t(hs::findDof(flexDof(c, k)));
        bent[dof] = prof.limits[dof].hi;
      }
      const double change = meshVolume(topo, hs::posedMesh(prof, topo, bent.data())) - v0;
      std::printf(" %s %+.1f%%", b == 4 ? "MCP+IP" : flexDof(c, b).c_str(), 100 * change / finger);
    }
    std::printf("\n");
  }
}

} // namespace
