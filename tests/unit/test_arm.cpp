// The long arm of the views (host/render/arm.h): its ring is the forearm's end, bit for bit; it
// runs along the forearm's axis (the skeleton's, an independent derivation) in any pose and
// mirrored; the scene it makes is closed and faces out (the mesh audit's ray parity).
#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"
#include "host/model/layout.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/random_poses.h"
#include "host/render/arm.h"
#include "host/render/mesh_audit.h"
#include "host/util/error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <tuple>
#include <vector>

namespace {

const hs::HandProfile& prof() {
  static const hs::HandProfile p = hs::loadProfile("default");
  return p;
}

struct Fixture {
  hs::Topology topo = hs::buildTopology(8, prof().rig);
  hs::PosedBatch rest = hs::posedMesh(prof(), topo, prof().rest.data());
  hs::ArmModel arm = hs::makeArmModel(topo, rest.positions.data());
};
const Fixture& fixture() {
  static const Fixture f;
  return f;
}

TEST(Arm, RingIsTheForearmsEndAndReplacesTheDome) {
  const Fixture& f = fixture();
  // 8 patches of T = 8 quads around: 64 distinct positions, every one at the forearm's end
  // (the wrist row's z plus the profile's forearm length), the same z bit for bit.
  ASSERT_EQ(f.arm.ring.size(), 64u);
  const float end = float(prof().palm.wrist.z + prof().palm.forearm_length);
  std::set<std::tuple<float, float, float>> distinct;
  for (uint32_t v : f.arm.ring) {
    const float* p = &f.rest.positions[size_t(v) * 3];
    EXPECT_EQ(p[2], end);
    distinct.emplace(p[0], p[1], p[2]);
  }
  EXPECT_EQ(distinct.size(), 64u);
  // The dome's 8 x 8 x 2 triangles, less its 64 degenerate apex ones, are gone; the arm adds 12
  // segments and a cap around the ring.
  EXPECT_EQ(f.arm.triangleCount(), f.topo.triangle_count - 960 + 12 * 64 * 2 + 64);
  EXPECT_EQ(f.arm.part_ids.size(), f.arm.vertexCount());
  for (size_t v = f.arm.mesh_vertices; v < f.arm.vertexCount(); ++v)
    EXPECT_EQ(hs::partNames()[f.arm.part_ids[v]], "forearm");
}

TEST(Arm, SceneIsClosedAndFacesOut) {
  // Every triangle of the arm (and of the hand without its dome) faces out of the closed scene:
  // the point just off its centroid along its normal is outside, by ray parity over the whole
  // scene (the audit shares no code with the arm).
  const Fixture& f = fixture();
  std::vector<float> positions, normals;
  hs::armScene(f.arm, f.rest.positions.data(), f.rest.normals.data(), positions, normals);
  hs::AuditMesh mesh{positions.data(), f.arm.vertexCount(), f.arm.indices.data(),
                     f.arm.triangleCount()};
  const hs::FlippedTriangles flips = hs::flippedTriangles(mesh);
  EXPECT_EQ(flips.checked, f.arm.triangleCount());
  EXPECT_TRUE(flips.flipped.empty())
      << flips.flipped.size() << " flipped, first " << flips.flipped.front();
  // And the mirrored indices face out of the mirrored scene.
  for (size_t v = 0; v < f.arm.vertexCount(); ++v) positions[v * 3] = -positions[v * 3];
  mesh.indices = f.arm.indices_mirrored.data();
  EXPECT_TRUE(hs::flippedTriangles(mesh).flipped.empty());
}

TEST(Arm, RunsAlongTheForearmsAxisInAnyPoseAndMirrored) {
  const Fixture& f = fixture();
  hs::RandomPoseRange range;
  range.max_rotation_deg = 180;
  range.max_translation_mm = 200;
  const size_t n = 20;
  const std::vector<float> poses = hs::randomPoses(prof(), 5, n, range);
  const size_t ring = f.arm.ring.size();
  for (size_t i = 0; i < n; ++i) {
    const float* pose = &poses[i * hs::kNumDofs];
    const hs::PosedBatch posed = hs::posedMesh(prof(), f.topo, pose);
    // The skeleton's hand frame: the forearm is rigid along its +z.
    float dofs[hs::kDofFloatsPerPose];
    hs::poseToKernelUnits(dofs, pose);
    HsSkeleton sk;
    hs_skeleton(&prof().rig, dofs, &sk);
    const double axis[3] = {sk.axis_z.x, sk.axis_z.y, sk.axis_z.z};
    for (const bool mirrored : {false, true}) {
      std::vector<float> p = posed.positions, nrm = posed.normals, sp, sn;
      if (mirrored)
        for (size_t v = 0; v < f.topo.vertex_count; ++v)
          p[v * 3] = -p[v * 3], nrm[v * 3] = -nrm[v * 3];
      hs::armScene(f.arm, p.data(), nrm.data(), sp, sn);
      const double want[3] = {mirrored ? -axis[0] : axis[0], axis[1], axis[2]};
      for (size_t k = 0; k < ring; ++k) {
        const float* near = &sp[(f.arm.mesh_vertices + k) * 3];
        const float* far = &sp[(f.arm.mesh_vertices + (hs::kArmRings - 1) * ring + k) * 3];
        const float* mesh = &p[size_t(f.arm.ring[k]) * 3];
        for (int c = 0; c < 3; ++c) {
          EXPECT_EQ(near[c], mesh[c]); // the first ring is the forearm's own
          EXPECT_NEAR((far[c] - near[c]) / hs::kArmLengthMm, want[c], 2e-5) << "pose " << i;
        }
        // Its normals are the ring's, perpendicular to the axis.
        const float* tn = &sn[(f.arm.mesh_vertices + k) * 3];
        const float* mn = &nrm[size_t(f.arm.ring[k]) * 3];
        EXPECT_NEAR(tn[0] * want[0] + tn[1] * want[1] + tn[2] * want[2], 0, 1e-6);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(tn[c], mn[c], 1e-5);
      }
    }
  }
}

TEST(Arm, NamesAndTheAutoRule) {
  EXPECT_EQ(hs::parseArm("long"), hs::ArmKind::kLong);
  EXPECT_EQ(hs::resolveArm(hs::ArmKind::kAuto, true, true), hs::ArmKind::kLong);
  EXPECT_EQ(hs::resolveArm(hs::ArmKind::kAuto, false, true), hs::ArmKind::kStub);
  EXPECT_EQ(hs::resolveArm(hs::ArmKind::kAuto, true, false), hs::ArmKind::kStub);
  EXPECT_EQ(hs::resolveArm(hs::ArmKind::kStub, true, true), hs::ArmKind::kStub);
  try {
    hs::parseArm("elbow");
    FAIL();
  } catch (const hs::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'elbow' (auto, stub, long)"), std::string::npos);
  }
  // The tubes' palm has no forearm to continue.
  const hs::HandProfile tubes = hs::loadProfile("tubes");
  const hs::Topology topo = hs::buildTopology(4, tubes.rig);
  const hs::PosedBatch rest = hs::posedMesh(tubes, topo, tubes.rest.data());
  EXPECT_THROW(hs::makeArmModel(topo, rest.positions.data()), hs::Error);
}

} // namespace
