// The thumb base of the default hand (the collar: thenar eminence and first web) against exact
// references: triangle pairs that cross (hs::selfIntersections, triangle-triangle tests) and
// triangles facing into the volume (hs::flippedTriangles, ray parity), on the gestures, the
// bundled poses and a grid over the thumb's CMC range, with the collar's rigid row 1 and with
// the rule that recomputes row 1 per pose (HsRig::collar_rigid = 0), which let the collar sweep
// through the palm.
#include "host/eval/posed_mesh.h"
#include "host/job/pipeline.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/pose_io.h"
#include "host/render/mesh_audit.h"
#include "host/render/penetration.h"
#include "tests/hand_geometry_support.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace {

using hs_test::SelfAudit;

SelfAudit audit(const HsRig& rig, const hs::Topology& topo, const float* pose, size_t flip_stride,
                bool inward = false) {
  return hs_test::auditSelf(rig, topo, hs_test::vertexBodies(topo), pose, flip_stride, inward);
}

std::vector<float> restWithThumb(const hs::HandProfile& prof, float cmc_flex, float cmc_abd) {
  std::vector<float> pose(prof.rest.begin(), prof.rest.end());
  pose[size_t(hs::findDof("thumb_cmc_flex"))] = cmc_flex;
  pose[size_t(hs::findDof("thumb_cmc_abd"))] = cmc_abd;
  return pose;
}

TEST(ThumbBase, GesturesDoNotCrossThemselvesOrFaceInward) {
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::Topology topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
  const hs::PoseBatch g = hs::readPoses(hs_test::dataFile("gestures.csv"), prof);
  HsRig follow = prof.rig;
  follow.collar_rigid = 0.0f;
  size_t crossing_before = 0;
  for (size_t i = 0; i < g.count; ++i) {
    const SelfAudit a = audit(prof.rig, topo, g.pose(i), 3, true);
    EXPECT_EQ(a.same_body, 0u) << g.ids[i];
    EXPECT_EQ(a.flipped, 0u) << g.ids[i];
    EXPECT_EQ(a.inward, 0u) << g.ids[i];
    EXPECT_EQ(a.unclosed, 0u) << g.ids[i];
    crossing_before += audit(follow, topo, g.pose(i), 0).same_body > 0;
  }
  // The per-pose rule crosses in some gestures: the audit sees what it is meant to see.
  std::printf("  gestures crossing themselves: 0 (row 1 per pose: %zu of %zu)\n", crossing_before,
              g.count);
  EXPECT_GT(crossing_before, 0u);
}

// Over the thumb's CMC range (flexion x abduction, every other DOF at rest): the rigid row 1
// leaves at most two thirds as many poses whose surface crosses itself as the per-pose rule
// (26 against 43 of 81 today). (The
// rest are flexed with little abduction, the thumb pressed onto the palm: the sampler rejects
// most of them, and the bundled poses avoid them; docs/hand-model.md.)
TEST(ThumbBase, RigidCollarKeepsTheCollarOutOfThePalmOverTheCmcRange) {
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::Topology topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
  HsRig follow = prof.rig;
  follow.collar_rigid = 0.0f;
  size_t rigid = 0, per_pose = 0, poses = 0;
  for (float flex = -20; flex <= 60; flex += 10)
    for (float abd = -15; abd <= 70; abd += 10) {
      const std::vector<float> pose = restWithThumb(prof, flex, abd);
      rigid += audit(prof.rig, topo, pose.data(), 0).same_body > 0;
      per_pose += audit(follow, topo, pose.data(), 0).same_body > 0;
      ++poses;
    }
  std::printf("  CMC grid: %zu of %zu poses cross themselves (row 1 per pose: %zu)\n", rigid, poses,
              per_pose);
  EXPECT_LE(3 * rigid, 2 * per_pose);
}

// The bundled poses (data/make_poses.py redraws any deeper than 1 mm by the runs' measure):
// each within 1 mm, and none whose surface crosses itself within a body, counted exactly
// (412 of 1,000 did with the per-pose rule; 10 with the rigid row 1 before the coupled MCP and
// thumb limits, tests/unit/test_hand_folds.cpp).
TEST(ThumbBase, BundledPosesDoNotCrossThemselves) {
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::Topology topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
  const hs::PoseBatch poses = hs::readPoses(hs_test::dataFile("poses.csv"), prof);
  const std::shared_ptr<const hs::HandPenetrationModel> measure = hs::handPenetrationModel(prof);
  size_t crossing = 0, inward = 0;
  for (size_t i = 0; i < poses.count; ++i) {
    const SelfAudit a = audit(prof.rig, topo, poses.pose(i), 0, true);
    crossing += a.same_body > 0;
    inward += a.inward > 0;
    EXPECT_EQ(a.unclosed, 0u) << poses.ids[i];
    const hs::PosedBatch fine = hs::posedMesh(prof, *measure->topo, poses.pose(i));
    EXPECT_LE(hs::measurePenetration(measure->model, fine.positions.data()).depth_mm, 1.0)
        << poses.ids[i];
  }
  std::printf("  bundled poses crossing themselves: %zu of %zu, facing into themselves: %zu\n",
              crossing, poses.count, inward);
  EXPECT_EQ(crossing, 0u);
  EXPECT_EQ(inward, 0u);
}

} // namespace
