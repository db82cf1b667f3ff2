// Objects in the hand's scene (host/render/scene_object.h) against independent references:
// each primitive's signed distance against its closed-form values, its mesh against the
// closed-form volume, winding numbers and its own distance, and its placement over sampled
// poses against the hand's mesh measured exactly (point-to-triangle distances, winding numbers
// of both meshes), not with the product's signed distance.
#include "host/eval/posed_mesh.h"
#include "host/job/pipeline.h"
#include "host/job/sample.h"
#include "host/model/profile.h"
#include "host/poses/sampler.h"
#include "host/render/mesh_audit.h"
#include "host/render/scene_object.h"
#include "tests/hand_geometry_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace {

using hs_test::D3;
constexpr double kPi = 3.14159265358979323846;

hs::SceneObject object(hs::ObjectKind kind, double s0, double s1, double s2) {
  hs::SceneObject o;
  o.kind = kind;
  o.size[0] = s0, o.size[1] = s1, o.size[2] = s2;
  o.centre[0] = 10, o.centre[1] = -20, o.centre[2] = 30;
  // 30 degrees about x, then 50 about z: r = Rz Rx
  const double a = 30 * kPi / 180, b = 50 * kPi / 180;
  const double rx[9] = {1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a)};
  const double rz[9] = {std::cos(b), -std::sin(b), 0, std::sin(b), std::cos(b), 0, 0, 0, 1};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      o.rotation[3 * i + j] = 0;
      for (int k = 0; k < 3; ++k) o.rotation[3 * i + j] += rz[3 * i + k] * rx[3 * k + j];
    }
  return o;
}

// A point given in the object's frame, in hand space.
D3 at(const hs::SceneObject& o, D3 p) {
  const double* r = o.rotation;
  return {o.centre[0] + r[0] * p.x + r[1] * p.y + r[2] * p.z,
          o.centre[1] + r[3] * p.x + r[4] * p.y + r[5] * p.z,
          o.centre[2] + r[6] * p.x + r[7] * p.y + r[8] * p.z};
}

double sdf(const hs::SceneObject& o, D3 p) {
  const double q[3] = {p.x, p.y, p.z};
  return o.signedDistance(q);
}

hs::AuditMesh auditMesh(const hs::ObjectMesh& m) {
  return {m.positions.data(), m.positions.size() / 3, m.indices.data(), m.indices.size() / 3,
          nullptr};
}

TEST(SceneObject, SignedDistancesAreTheClosedFormOnes) {
  const hs::SceneObject sphere = object(hs::ObjectKind::kSphere, 25, 0, 0);
  EXPECT_NEAR(sdf(sphere, at(sphere, {0, 0, 0})), -25, 1e-9);
  EXPECT_NEAR(sdf(sphere, at(sphere, {3, 4, 12 + 13 * 0})), std::sqrt(9 + 16 + 144.0) - 25, 1e-9);
  const hs::SceneObject box = object(hs::ObjectKind::kBox, 10, 20, 30);
  EXPECT_NEAR(sdf(box, at(box, {0, 0, 0})), -10, 1e-9);
  EXPECT_NEAR(sdf(box, at(box, {15, 0, 0})), 5, 1e-9);
  EXPECT_NEAR(sdf(box, at(box, {13, 24, 30})), 5, 1e-9);                   // beyond an edge: (3, 4)
  EXPECT_NEAR(sdf(box, at(box, {12, 20, 36})), std::sqrt(4 + 36.0), 1e-9); // a corner's region
  EXPECT_NEAR(sdf(box, at(box, {0, 18, 5})), -2, 1e-9);
  const hs::SceneObject cyl = object(hs::ObjectKind::kCylinder, 10, 40, 0);
  EXPECT_NEAR(sdf(cyl, at(cyl, {0, 0, 0})), -10, 1e-9);
  EXPECT_NEAR(sdf(cyl, at(cyl, {6, 8, 0})), 0, 1e-9);
  EXPECT_NEAR(sdf(cyl, at(cyl, {0, 0, 47})), 7, 1e-9);
  EXPECT_NEAR(sdf(cyl, at(cyl, {13, 0, 44})), 5, 1e-9); // beyond the rim: (3, 4)
  const hs::SceneObject cap = object(hs::ObjectKind::kCapsule, 10, 40, 0);
  EXPECT_NEAR(sdf(cap, at(cap, {0, 0, 0})), -10, 1e-9);
  EXPECT_NEAR(sdf(cap, at(cap, {0, 0, 57})), 7, 1e-9);
  EXPECT_NEAR(sdf(cap, at(cap, {0, 12, 43})), std::sqrt(144 + 9.0) - 10, 1e-9);
  EXPECT_NEAR(sdf(cap, at(cap, {15, 0, -20})), 5, 1e-9);
}

TEST(SceneObject, MeshesAreClosedOutwardAndOnTheSurface) {
  struct Case {
    hs::SceneObject o;
    double volume;
  };
  const double r = 20, h = 35;
  const std::vector<Case> cases = {
      {object(hs::ObjectKind::kSphere, r, 0, 0), 4.0 / 3.0 * kPi * r * r * r},
      {object(hs::ObjectKind::kBox, 15, 25, 40), 8.0 * 15 * 25 * 40},
      {object(hs::ObjectKind::kCylinder, r, h, 0), kPi * r * r * 2 * h},
      {object(hs::ObjectKind::kCapsule, r, h, 0),
       4.0 / 3.0 * kPi * r * r * r + kPi * r * r * 2 * h}};
  for (const Case& c : cases) {
    const char* name = hs::objectKindNames()[size_t(c.o.kind)].c_str();
    hs::ObjectMesh m;
    hs::objectMesh(c.o, m);
    const hs::AuditMesh mesh = auditMesh(m);
    // Inscribed polygons of 48 sides and 24 bands lose at most 1% of the volume; a box none.
    const double v = hs::enclosedVolume(mesh);
    EXPECT_LE(v, c.volume * (1 + 1e-6)) << name;
    EXPECT_GE(v, c.volume * (c.o.kind == hs::ObjectKind::kBox ? 1 - 1e-6 : 0.99)) << name;
    const double inside[3] = {c.o.centre[0], c.o.centre[1], c.o.centre[2]};
    const D3 far = at(c.o, {0, 0, 200});
    const double outside[3] = {far.x, far.y, far.z};
    EXPECT_NEAR(hs::windingNumber(mesh, inside), 1.0, 1e-6) << name;
    EXPECT_NEAR(hs::windingNumber(mesh, outside), 0.0, 1e-6) << name;
    EXPECT_TRUE(hs::flippedTriangles(mesh).flipped.empty()) << name;
    EXPECT_EQ(hs::selfIntersections(mesh, 0).count, 0u) << name;
    for (size_t k = 0; k < m.positions.size() / 3; ++k) {
      const double p[3] = {m.positions[3 * k], m.positions[3 * k + 1], m.positions[3 * k + 2]};
      ASSERT_NEAR(c.o.signedDistance(p), 0.0, 1e-4) << name << " vertex " << k;
      // The normal is the distance's gradient: a step along it raises the distance by the step.
      const double q[3] = {p[0] + 0.5 * m.normals[3 * k], p[1] + 0.5 * m.normals[3 * k + 1],
                           p[2] + 0.5 * m.normals[3 * k + 2]};
      ASSERT_NEAR(c.o.signedDistance(q), 0.5, 1e-3) << name << " vertex " << k;
    }
  }
}

TEST(SceneObject, MirroredObjectIsTheMirrorImage) {
  for (hs::ObjectKind kind : {hs::ObjectKind::kSphere, hs::ObjectKind::kCylinder,
                              hs::ObjectKind::kBox, hs::ObjectKind::kCapsule}) {
    const hs::SceneObject o = object(kind, 12, 30, 21), m = o.mirrored();
    const double* r = m.rotation;
    const double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                       r[2] * (r[3] * r[7] - r[4] * r[6]);
    EXPECT_NEAR(det, 1.0, 1e-12);
    for (int k = 0; k < 50; ++k) {
      const double p[3] = {std::sin(k * 1.3) * 60, std::cos(k * 0.7) * 50 - 20, k * 1.7 - 10};
      const double q[3] = {-p[0], p[1], p[2]};
      EXPECT_NEAR(o.signedDistance(p), m.signedDistance(q), 1e-9);
    }
  }
}

// Over prior samples of the default hand, each kind placed by each pose's draws: the hand's
// vertices (T = 16, the placement's mesh) stay outside the object's mesh (its winding number)
// at the drawn clearance (their nearest distance to its triangles within 0.25 mm above it: the
// object touches when placed against the palm), and the object's vertices reach into the hand
// (its winding number) no deeper than the sampler's 1 mm allowance (distance to its triangles).
TEST(SceneObject, PlacedObjectsKeepTheirClearanceAndDoNotPassIntoTheHand) {
  const hs::HandProfile prof = hs::loadProfile("default");
  hs::SamplerOptions o;
  o.count = 12;
  o.seed = 77;
  const hs::PoseSampler sampler(prof, o, hs::makePenetrationCheck(prof));
  const hs::Topology topo = hs::buildTopology(hs::kPenetrationTess, prof.rig);
  double deepest = 0, worst_over = 0;
  size_t placements = 0, touching = 0, checked = 0;
  for (size_t k = 0; k < o.count; ++k) {
    float pose[hs::kNumDofs];
    sampler.draw(k, pose);
    const hs::PosedBatch hand = hs::posedMesh(prof, topo, pose);
    const float* hp = hand.positionsOf(0, topo);
    const hs::AuditMesh hand_mesh{hp, topo.vertex_count, topo.indices.data(), topo.triangle_count,
                                  nullptr};
    for (hs::ObjectKind kind : {hs::ObjectKind::kSphere, hs::ObjectKind::kCylinder,
                                hs::ObjectKind::kBox, hs::ObjectKind::kCapsule}) {
      const hs::SceneObject obj =
          hs::placeObject(kind, 5, k, hp, topo.vertex_count, hand.jointsOf(0));
      ASSERT_EQ(obj.kind, kind);
      hs::ObjectMesh m;
      hs::objectMesh(obj, m);
      const hs::AuditMesh om = auditMesh(m);
      const size_t ot = m.indices.size() / 3;
      // Hand vertices near the object: outside its mesh, nearest at the clearance.
      double reach = 0; // the object's farthest surface point from its centre
      for (int c = 0; c < 3; ++c) reach += obj.size[c] * obj.size[c];
      reach = kind == hs::ObjectKind::kCapsule ? obj.size[0] + obj.size[1] : std::sqrt(reach);
      reach += obj.clearance_mm + 2;
      double nearest = 1e30;
      for (size_t v = 0; v < topo.vertex_count; ++v) {
        const D3 p = hs_test::loadD3(hp + 3 * v);
        if (hs_test::dist(p, D3{obj.centre[0], obj.centre[1], obj.centre[2]}) > reach) continue;
        const double q[3] = {p.x, p.y, p.z};
        ASSERT_LT(hs::windingNumber(om, q), 0.5) << "sample " << k << " vertex " << v;
        for (size_t t = 0; t < ot; ++t) {
          const uint32_t* i = &m.indices[3 * t];
          nearest = std::min(
              nearest, hs_test::pointTriangleDistance(p, hs_test::loadD3(&m.positions[3 * i[0]]),
                                                      hs_test::loadD3(&m.positions[3 * i[1]]),
                                                      hs_test::loadD3(&m.positions[3 * i[2]])));
        }
      }
      ASSERT_LT(nearest, 1e29) << "sample " << k << " " << hs::objectKindNames()[size_t(kind)]
                               << ": no hand vertex near the object";
      // The mesh lies inside the exact surface: at least the clearance, at most 0.25 mm more.
      EXPECT_GE(nearest, obj.clearance_mm - 1e-3) << "sample " << k;
      EXPECT_LE(nearest, obj.clearance_mm + 0.25) << "sample " << k;
      worst_over = std::max(worst_over, nearest - obj.clearance_mm);
      touching += obj.placement == hs::ObjectPlacement::kPalm;
      EXPECT_LE(obj.clearance_mm, obj.placement == hs::ObjectPlacement::kPalm ? 2.0 : 60.0);
      // Object vertices inside the hand: no deeper than 1 mm. A vertex within 8 mm of the hand's
      // surface (every triangle is smaller) is inside when its winding number about the hand's
      // closed mesh is over 1/2; its depth is then its distance to the nearest triangle.
      for (size_t v = 0; v < m.positions.size() / 3; ++v) {
        const D3 p = hs_test::loadD3(&m.positions[3 * v]);
        double near_hand = 1e30;
        for (size_t t = 0; t < topo.triangle_count; ++t) {
          const uint32_t* i = &topo.indices[3 * t];
          const D3 a = hs_test::loadD3(hp + 3 * i[0]);
          if (hs_test::dist(p, a) > 8) continue;
          near_hand = std::min(near_hand,
                               hs_test::pointTriangleDistance(p, a, hs_test::loadD3(hp + 3 * i[1]),
                                                              hs_test::loadD3(hp + 3 * i[2])));
        }
        if (near_hand > 8) continue;
        ++checked;
        const double q[3] = {p.x, p.y, p.z};
        if (hs::windingNumber(hand_mesh, q) > 0.5) deepest = std::max(deepest, near_hand);
      }
      ++placements;
    }
  }
  std::printf("  %zu placements (%zu against the palm): nearest hand vertex at most %.3f mm past "
              "the clearance; %zu object vertices near the hand, at most %.3f mm into it\n",
              placements, touching, worst_over, checked, deepest);
  EXPECT_LE(deepest, 1.0);
  EXPECT_GT(touching, 0u);
}

TEST(SceneObject, KindsAndPlacementsAreNamed) {
  EXPECT_EQ(hs::parseObjectKind("capsule"), hs::ObjectKind::kCapsule);
  EXPECT_EQ(hs::parseObjectKind("none"), hs::ObjectKind::kNone);
  try {
    hs::parseObjectKind("teapot");
    FAIL() << "no error";
  } catch (const hs::Error& e) {
    EXPECT_NE(std::string(e.what()).find("teapot"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cylinder"), std::string::npos);
  }
  EXPECT_EQ(hs::objectPartId(), hs::backgroundPartId() + 1);
}

} // namespace
