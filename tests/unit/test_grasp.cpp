// Grasps (host/job/grasp.h) against exact references, not the grasp's own signed distances: the
// closed hand's vertices (T = 16) are outside the object's mesh (winding numbers), each finger
// that counts as touching has a vertex within the tolerance of the object's mesh (point-to-
// triangle distances) at the recorded contact, the fingers that do not touch are farther, the
// closed pose stays within the profile's limits, and grasps hold the object with the thumb and
// fingers (most chains touch), over the gestures and sampled poses.
#include "host/eval/posed_mesh.h"
#include "host/job/grasp.h"
#include "host/job/pipeline.h"
#include "host/job/sample.h"
#include "host/model/dofs.h"
#include "host/poses/pose_io.h"
#include "host/poses/sampler.h"
#include "host/render/mesh_audit.h"
#include "tests/hand_geometry_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace {

using hs_test::D3;

// Distance from p to the object's mesh.
double meshDistance(const hs::ObjectMesh& m, D3 p) {
  double best = 1e30;
  for (size_t t = 0; t < m.indices.size(); t += 3)
    best = std::min(
        best, hs_test::pointTriangleDistance(p, hs_test::loadD3(&m.positions[3 * m.indices[t]]),
                                             hs_test::loadD3(&m.positions[3 * m.indices[t + 1]]),
                                             hs_test::loadD3(&m.positions[3 * m.indices[t + 2]])));
  return best;
}

TEST(Grasp, FingersCloseOntoTheObjectWithoutPassingIntoIt) {
  const hs::HandProfile prof = hs::loadProfile("default");
  const std::shared_ptr<const hs::HandPenetrationModel> pen = hs::handPenetrationModel(prof);
  const hs::GraspModel model = hs::makeGraspModel(prof, pen->topo);
  const hs::Topology& topo = *pen->topo;
  // The gestures, then prior samples.
  std::vector<std::vector<float>> poses;
  const hs::PoseBatch g = hs::readPoses(hs_test::dataFile("gestures.csv"), prof);
  for (size_t i = 0; i < g.count; ++i) poses.emplace_back(g.pose(i), g.pose(i) + hs::kNumDofs);
  hs::SamplerOptions o;
  o.count = 12;
  o.seed = 31;
  const hs::PoseSampler sampler(prof, o, hs::makePenetrationCheck(prof));
  for (size_t k = 0; k < o.count; ++k) {
    std::vector<float> p(hs::kNumDofs);
    sampler.draw(k, p.data());
    poses.push_back(p);
  }
  size_t grasps = 0, touching = 0, thumb_and_two = 0;
  double worst_gap = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    std::vector<float> pose = poses[i];
    const hs::SceneObject obj =
        hs::graspObject(hs::ObjectKind::kMixed, 7, i, prof, prof.rig, model, pose.data());
    ASSERT_TRUE(obj.grasp);
    // Within the limits, coupled ones included.
    for (int d = 0; d < hs::kNumDofs; ++d) {
      const hs::DofLimit lim = hs::limitInPose(prof, d, pose.data());
      EXPECT_GE(pose[size_t(d)], lim.lo - 1e-4) << "pose " << i << " dof " << d;
      EXPECT_LE(pose[size_t(d)], lim.hi + 1e-4) << "pose " << i << " dof " << d;
    }
    hs::ObjectMesh mesh;
    hs::objectMesh(obj, mesh);
    const hs::AuditMesh om{mesh.positions.data(), mesh.positions.size() / 3, mesh.indices.data(),
                           mesh.indices.size() / 3, nullptr};
    const hs::PosedBatch hand = hs::posedMesh(prof, topo, pose.data());
    const float* hp = hand.positionsOf(0, topo);
    // Nothing inside the object: the hand's vertices near it are outside its mesh.
    double reach = 0;
    for (int c = 0; c < 3; ++c) reach += obj.size[c] * obj.size[c];
    reach = std::sqrt(reach) + obj.size[0] + 2;
    const D3 centre{obj.centre[0], obj.centre[1], obj.centre[2]};
    for (size_t v = 0; v < topo.vertex_count; ++v) {
      const D3 p = hs_test::loadD3(hp + 3 * v);
      if (hs_test::dist(p, centre) > reach) continue;
      const double q[3] = {p.x, p.y, p.z};
      ASSERT_LT(hs::windingNumber(om, q), 0.5) << "pose " << i << " vertex " << v;
    }
    // Per chain: the nearest of its vertices to the object's mesh, against what was recorded.
    size_t chains_touching = 0;
    for (int c = 0; c < 5; ++c) {
      double nearest = 1e30;
      for (uint32_t v : model.vertices[size_t(c)]) {
        const D3 p = hs_test::loadD3(hp + 3 * v);
        if (hs_test::dist(p, centre) > reach) continue;
        nearest = std::min(nearest, meshDistance(mesh, p));
      }
      // The mesh is inscribed in the surface (0.25 mm of sag at most).
      if (obj.touching[c]) {
        ++chains_touching;
        EXPECT_LE(nearest, hs::kGraspToleranceMm + 0.25) << "pose " << i << " chain " << c;
        const D3 at{obj.contact[c][0], obj.contact[c][1], obj.contact[c][2]};
        EXPECT_LE(meshDistance(mesh, at), hs::kGraspToleranceMm + 0.25) << "pose " << i;
        worst_gap = std::max(worst_gap, nearest);
      } else {
        EXPECT_GT(nearest, hs::kGraspToleranceMm - 1e-6) << "pose " << i << " chain " << c;
      }
    }
    ++grasps;
    touching += chains_touching;
    thumb_and_two += obj.touching[0] && chains_touching >= 3;
    if (!(obj.touching[0] && chains_touching >= 3))
      std::printf("  pose %zu: %s, thumb abd %.0f cmc %.0f, gaps %.1f %.1f %.1f %.1f %.1f\n", i,
                  hs::objectKindNames()[size_t(obj.kind)].c_str(),
                  pose[size_t(hs::findDof("thumb_cmc_abd"))],
                  pose[size_t(hs::findDof("thumb_cmc_flex"))], obj.gap_mm[0], obj.gap_mm[1],
                  obj.gap_mm[2], obj.gap_mm[3], obj.gap_mm[4]);
  }
  std::printf("  %zu grasps: %.1f chains of 5 touch on average (at most %.2f mm from the "
              "object's mesh), %zu with the thumb and two fingers or more\n",
              grasps, double(touching) / double(grasps), worst_gap, thumb_and_two);
  // Grasps, not objects resting in the palm: most chains touch, most grasps oppose the thumb.
  EXPECT_GE(touching * 10, grasps * 5 * 6);
  EXPECT_GE(thumb_and_two * 10, grasps * 7);
}

} // namespace
