// The mesh audit (host/render/mesh_audit.h), an independent reference for the posed meshes:
// closed-form cases (crossing, touching and parallel triangles, a tetrahedron, a cube, a cube
// with one face reversed, a strip folded through itself, UV spheres), then one measurement of
// the hand (the rest pose and the gestures of data/gestures.csv at T = 8), printed; only what is
// true and stable at rest is asserted (a positive volume, no flipped triangle).
#include "host/eval/posed_mesh.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/pose_io.h"
#include "host/render/mesh_audit.h"
#include "tests/hand_geometry_support.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Mesh {
  std::vector<float> positions;
  std::vector<uint32_t> indices;
  std::vector<uint8_t> body;
  uint32_t add(double x, double y, double z, uint8_t b = 0) {
    positions.insert(positions.end(), {float(x), float(y), float(z)});
    body.push_back(b);
    return uint32_t(body.size() - 1);
  }
  void tri(uint32_t a, uint32_t b, uint32_t c) { indices.insert(indices.end(), {a, b, c}); }
  hs::AuditMesh view() const {
    return {positions.data(), body.size(), indices.data(), indices.size() / 3, body.data()};
  }
};

// P: a right triangle in z = 0; Q crosses it, in the plane x = 0.5, along y in [0.2, 1].
const double kP[3][3] = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}};
const double kQCross[3][3] = {{0.5, 0.2, -1}, {0.5, 0.2, 1}, {0.5, 1.0, 0}};

Mesh twoTriangles(const double p[3][3], const double q[3][3]) {
  Mesh m;
  for (int i = 0; i < 3; ++i) m.add(p[i][0], p[i][1], p[i][2], 0);
  for (int i = 0; i < 3; ++i) m.add(q[i][0], q[i][1], q[i][2], 1);
  m.tri(0, 1, 2);
  m.tri(3, 4, 5);
  return m;
}

TEST(MeshAudit, TwoTrianglesCrossing) {
  EXPECT_TRUE(hs::trianglesIntersect(kP, kQCross));
  EXPECT_TRUE(hs::trianglesIntersect(kQCross, kP));
  const Mesh m = twoTriangles(kP, kQCross);
  const hs::SelfIntersections s = hs::selfIntersections(m.view());
  EXPECT_EQ(s.count, 1u);
  EXPECT_EQ(s.cross_body, 1u);
  EXPECT_EQ(s.same_body, 0u);
  ASSERT_EQ(s.pairs.size(), 1u);
  EXPECT_EQ(s.pairs[0].a, 0u);
  EXPECT_EQ(s.pairs[0].b, 1u);
  EXPECT_FALSE(s.pairs[0].same_body);
}

TEST(MeshAudit, TrianglesSharingAVertexAreSkipped) {
  // Q starts at P's corner (0, 0, 0) and crosses P along the segment to (1, 1, 0): the two meet,
  // but a pair sharing a vertex is skipped, by index and by an exact copy of the position.
  const double q[3][3] = {{0, 0, 0}, {1, 1, -1}, {1, 1, 1}};
  EXPECT_TRUE(hs::trianglesIntersect(kP, q));
  Mesh copy = twoTriangles(kP, q); // vertex 3 is a bit-identical copy of vertex 0
  EXPECT_EQ(hs::selfIntersections(copy.view()).count, 0u);
  Mesh shared;
  for (int i = 0; i < 3; ++i) shared.add(kP[i][0], kP[i][1], kP[i][2]);
  shared.add(1, 1, -1);
  shared.add(1, 1, 1);
  shared.tri(0, 1, 2);
  shared.tri(0, 3, 4);
  EXPECT_EQ(hs::selfIntersections(shared.view()).count, 0u);
  // Touching at a vertex without sharing it (Q's corner on P's interior) does meet.
  const double touch[3][3] = {{0.5, 0.5, 0}, {1, 1, 1}, {0.5, 1, 1}};
  EXPECT_TRUE(hs::trianglesIntersect(kP, touch));
}

TEST(MeshAudit, ParallelAndCoplanarTriangles) {
  const double up[3][3] = {{0, 0, 1}, {2, 0, 1}, {0, 2, 1}};
  EXPECT_FALSE(hs::trianglesIntersect(kP, up));
  EXPECT_EQ(hs::selfIntersections(twoTriangles(kP, up).view()).count, 0u);
  const double overlap[3][3] = {{0.5, 0.5, 0}, {3, 0.5, 0}, {0.5, 3, 0}};
  EXPECT_TRUE(hs::trianglesIntersect(kP, overlap));
  const double apart[3][3] = {{1.5, 1.5, 0}, {3, 1.5, 0}, {1.5, 3, 0}}; // beyond x + y = 2
  EXPECT_FALSE(hs::trianglesIntersect(kP, apart));
}

// The regular-corner tetrahedron (0, a e_x, a e_y, a e_z): volume a^3 / 6.
Mesh tetrahedron(double a) {
  Mesh m;
  m.add(0, 0, 0);
  m.add(a, 0, 0);
  m.add(0, a, 0);
  m.add(0, 0, a);
  m.tri(0, 2, 1);
  m.tri(0, 1, 3);
  m.tri(0, 3, 2);
  m.tri(1, 2, 3);
  return m;
}

// Cube of side s at corner o; vertex x + 2y + 4z; faces -z, +z, -y, +y, -x, +x (2 triangles
// each, in that order: the +z face is triangles 2 and 3).
Mesh cube(double s, double ox, double oy, double oz) {
  Mesh m;
  for (int v = 0; v < 8; ++v) m.add(ox + s * (v & 1), oy + s * ((v >> 1) & 1), oz + s * (v >> 2));
  const uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.tri(q[0], q[1], q[2]);
    m.tri(q[0], q[2], q[3]);
  }
  return m;
}

TEST(MeshAudit, Tetrahedron) {
  const double a = 10;
  const Mesh m = tetrahedron(a);
  EXPECT_NEAR(hs::enclosedVolume(m.view()), a * a * a / 6, 1e-9);
  EXPECT_EQ(hs::selfIntersections(m.view()).count, 0u);
  const hs::FlippedTriangles f = hs::flippedTriangles(m.view());
  EXPECT_EQ(f.checked, 4u);
  EXPECT_TRUE(f.flipped.empty());
  EXPECT_EQ(f.winding_disagrees, 0u);
  // Normals: -x, -y, -z and (1, 1, 1)/sqrt 3. The three edges on the axes: 90 degrees; the three
  // of the slanted face: acos(-1/sqrt 3) = 125.26 degrees.
  const hs::SharpEdges at60 = hs::sharpEdges(m.view(), 60 * kPi / 180);
  EXPECT_EQ(at60.edge_count, 6u);
  EXPECT_EQ(at60.open_or_nonmanifold, 0u);
  EXPECT_EQ(at60.edges.size(), 6u);
  const hs::SharpEdges at100 = hs::sharpEdges(m.view(), 100 * kPi / 180);
  ASSERT_EQ(at100.edges.size(), 3u);
  for (const hs::SharpEdge& e : at100.edges) {
    EXPECT_NEAR(e.angle_rad, std::acos(-1 / std::sqrt(3.0)), 1e-9);
    EXPECT_NE(e.v0, 0u); // none touches the corner at the origin
  }
  const double inside[3] = {1, 1, 1}, outside[3] = {10, 10, 10};
  EXPECT_NEAR(hs::windingNumber(m.view(), inside), 1, 1e-12);
  EXPECT_NEAR(hs::windingNumber(m.view(), outside), 0, 1e-12);
}

TEST(MeshAudit, Cube) {
  const Mesh m = cube(10, 1, 2, 3);
  EXPECT_NEAR(hs::enclosedVolume(m.view()), 1000, 1e-9);
  EXPECT_EQ(hs::selfIntersections(m.view()).count, 0u);
  const hs::FlippedTriangles f = hs::flippedTriangles(m.view());
  EXPECT_EQ(f.checked, 12u);
  EXPECT_TRUE(f.flipped.empty());
  // 18 edges: the 12 of the cube at 90 degrees, the 6 face diagonals at 0.
  const hs::SharpEdges e = hs::sharpEdges(m.view(), 60 * kPi / 180);
  EXPECT_EQ(e.edge_count, 18u);
  EXPECT_EQ(e.open_or_nonmanifold, 0u);
  ASSERT_EQ(e.edges.size(), 12u);
  for (const hs::SharpEdge& s : e.edges) EXPECT_NEAR(s.angle_rad, kPi / 2, 1e-12);
}

TEST(MeshAudit, CubeWithOneFaceReversed) {
  Mesh m = cube(10, 1, 2, 3);
  for (size_t t : {2, 3}) std::swap(m.indices[t * 3 + 1], m.indices[t * 3 + 2]);
  // The +z face (z = 13, area 100) gave (1/3) z A of the volume; reversed it gives the negative.
  EXPECT_NEAR(hs::enclosedVolume(m.view()), 1000 - 2.0 / 3.0 * 13 * 100, 1e-9);
  const hs::FlippedTriangles f = hs::flippedTriangles(m.view());
  EXPECT_EQ(f.checked, 12u);
  EXPECT_EQ(f.flipped, (std::vector<uint32_t>{2, 3}));
  const hs::FlippedTriangles sampled = hs::flippedTriangles(m.view(), 3); // 0, 3, 6, 9
  EXPECT_EQ(sampled.checked, 4u);
  EXPECT_EQ(sampled.flipped, (std::vector<uint32_t>{3}));
  EXPECT_EQ(hs::selfIntersections(m.view()).count, 0u);
}

TEST(MeshAudit, StripFoldedThroughItself) {
  // A unit-wide strip (y in [0, 1]) along a polyline in the xz plane: flat along z = 0 from
  // x = 0 to 4, up to z = 2, back to x = 1.5, then straight down to z = -1 through the flat part.
  // Quad k (points k, k+1) is triangles 2k = (2k, 2k+2, 2k+3) and 2k+1 = (2k, 2k+3, 2k+1).
  const double path[8][2] = {{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}, {4, 2}, {1.5, 2}, {1.5, -1}};
  Mesh m;
  for (const auto& p : path) {
    m.add(p[0], 0, p[1]);
    m.add(p[0], 1, p[1]);
  }
  for (uint32_t k = 0; k + 1 < 8; ++k) {
    m.tri(2 * k, 2 * k + 2, 2 * k + 3);
    m.tri(2 * k, 2 * k + 3, 2 * k + 1);
  }
  // The down panel (triangles 12, 13) crosses quad 1 (x in [1, 2]; triangles 2, 3) along
  // x = 1.5, z = 0. There triangle 2 covers y in [0, 0.5] and 3 covers [0.5, 1] (diagonal
  // (1, 0) - (2, 1)); 12 covers [0, 2/3] and 13 covers [2/3, 1] (diagonal (y, z) = (0, 2) -
  // (1, -1)). So the pairs: (2, 12), (3, 12), (3, 13).
  const hs::SelfIntersections s = hs::selfIntersections(m.view());
  EXPECT_EQ(s.count, 3u);
  EXPECT_EQ(s.same_body, 3u);
  std::set<std::pair<uint32_t, uint32_t>> pairs;
  for (const auto& p : s.pairs) pairs.insert({p.a, p.b});
  EXPECT_EQ(pairs, (std::set<std::pair<uint32_t, uint32_t>>{{2, 12}, {3, 12}, {3, 13}}));
  EXPECT_EQ(hs::selfIntersections(m.view(), 2).pairs.size(), 2u); // capped, count not
  EXPECT_EQ(hs::selfIntersections(m.view(), 2).count, 3u);
}

TEST(MeshAudit, GridFindsWhatEveryPairFinds) {
  // A soup of 400 random triangles (edges up to ~3) in a 20 mm box, some sharing vertices: the
  // grid's candidates miss no pair that testing all pairs finds, and report none twice.
  Mesh m;
  uint32_t seed = 12345;
  auto next = [&] {
    seed = seed * 1664525u + 1013904223u;
    return double(seed >> 8) / double(1u << 24);
  };
  for (int t = 0; t < 400; ++t) {
    const double cx = 20 * next(), cy = 20 * next(), cz = 20 * next();
    const uint32_t a = (t % 5 == 4) ? m.indices[size_t(t - 1) * 3]
                                    : m.add(cx + 3 * next(), cy + 3 * next(), cz + 3 * next());
    const uint32_t b = m.add(cx + 3 * next(), cy + 3 * next(), cz + 3 * next());
    const uint32_t c = m.add(cx + 3 * next(), cy + 3 * next(), cz + 3 * next());
    m.tri(a, b, c);
  }
  std::set<std::pair<uint32_t, uint32_t>> expected;
  const size_t F = m.indices.size() / 3;
  for (uint32_t a = 0; a < F; ++a)
    for (uint32_t b = a + 1; b < F; ++b) {
      std::set<uint32_t> va(&m.indices[a * 3], &m.indices[a * 3] + 3);
      bool shared = false;
      for (int k = 0; k < 3; ++k) shared = shared || va.count(m.indices[b * 3 + k]);
      if (shared) continue;
      double p[3][3], q[3][3];
      for (size_t i = 0; i < 3; ++i)
        for (size_t k = 0; k < 3; ++k) {
          p[i][k] = m.positions[m.indices[a * 3 + i] * 3 + k];
          q[i][k] = m.positions[m.indices[b * 3 + i] * 3 + k];
        }
      if (hs::trianglesIntersect(p, q)) expected.insert({a, b});
    }
  const hs::SelfIntersections s = hs::selfIntersections(m.view(), 100000);
  std::set<std::pair<uint32_t, uint32_t>> found;
  for (const auto& p : s.pairs) found.insert({p.a, p.b});
  EXPECT_GT(expected.size(), 10u); // the soup is dense enough to matter
  EXPECT_EQ(found, expected);
  EXPECT_EQ(s.count, expected.size());
}

// UV sphere of radius r: poles and nlat - 1 rings of nlon vertices.
Mesh uvSphere(double r, int nlat, int nlon) {
  Mesh m;
  const uint32_t north = m.add(0, 0, r);
  for (int i = 1; i < nlat; ++i)
    for (int j = 0; j < nlon; ++j) {
      const double th = kPi * i / nlat, ph = 2 * kPi * j / nlon;
      m.add(r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), r * std::cos(th));
    }
  const uint32_t south = m.add(0, 0, -r);
  auto v = [&](int i, int j) { return uint32_t(1 + (i - 1) * nlon + (j % nlon)); };
  for (int j = 0; j < nlon; ++j) {
    m.tri(north, v(1, j), v(1, j + 1));
    for (int i = 1; i + 1 < nlat; ++i) {
      m.tri(v(i, j), v(i + 1, j), v(i + 1, j + 1));
      m.tri(v(i, j), v(i + 1, j + 1), v(i, j + 1));
    }
    m.tri(v(nlat - 1, j), south, v(nlat - 1, j + 1));
  }
  return m;
}

TEST(MeshAudit, UvSpheresConverge) {
  // The polyhedron is convex (each UV quad is a planar trapezoid) with its vertices on the
  // sphere: it lies inside the ball of radius r and contains the ball of radius rho, the least
  // distance from the centre to a face's plane (computed here from the vertices, in double).
  const double r = 10;
  double previous_error = 1e300;
  for (int n : {12, 48}) {
    const Mesh m = uvSphere(r, n, 2 * n);
    double rho = r;
    for (size_t t = 0; t < m.indices.size(); t += 3) {
      double p[3][3];
      for (size_t i = 0; i < 3; ++i)
        for (size_t k = 0; k < 3; ++k) p[i][k] = m.positions[m.indices[t + i] * 3 + k];
      const double e1[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
      const double e2[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
      const double nx = e1[1] * e2[2] - e1[2] * e2[1], ny = e1[2] * e2[0] - e1[0] * e2[2],
                   nz = e1[0] * e2[1] - e1[1] * e2[0];
      rho = std::min(rho, std::fabs(nx * p[0][0] + ny * p[0][1] + nz * p[0][2]) /
                              std::sqrt(nx * nx + ny * ny + nz * nz));
    }
    const double exact = 4.0 / 3.0 * kPi * r * r * r;
    const double v = hs::enclosedVolume(m.view());
    EXPECT_LE(v, exact * (1 + 1e-6)) << n;
    EXPECT_GE(v, 4.0 / 3.0 * kPi * rho * rho * rho) << n;
    EXPECT_LT(exact - v, previous_error) << n;
    previous_error = exact - v;
    EXPECT_EQ(hs::selfIntersections(m.view()).count, 0u) << n;
    const hs::FlippedTriangles f = hs::flippedTriangles(m.view(), n == 12 ? 1 : 7);
    EXPECT_GT(f.checked, 0u);
    EXPECT_TRUE(f.flipped.empty()) << n;
    EXPECT_EQ(f.winding_disagrees, 0u) << n;
    std::printf("  UV sphere %d x %d: volume %.4f of %.4f, lower bound %.4f\n", n, 2 * n, v, exact,
                4.0 / 3.0 * kPi * rho * rho * rho);
  }
}

// Two bodies: cube A (body 0) and cube B (body 1) overlapping by 2 in x. Over the whole mesh,
// ray parity is odd inside A's part that B overlaps: A's faces inside B count as facing in
// (with a 1 mm press, every contact would). Body by body none does; a reversed face still does.
Mesh twoOverlappingCubes() {
  Mesh m = cube(10, 0, 0, 0);
  const Mesh b = cube(10, 8, 0.5, 0.5);
  const uint32_t base = uint32_t(m.body.size());
  for (size_t v = 0; v < b.body.size(); ++v)
    m.add(b.positions[v * 3], b.positions[v * 3 + 1], b.positions[v * 3 + 2], 1);
  for (uint32_t i : b.indices) m.indices.push_back(base + i);
  return m;
}

TEST(MeshAudit, PerBodyFlipsIgnoreContactsWithOtherBodies) {
  Mesh m = twoOverlappingCubes();
  const hs::FlippedTriangles whole = hs::flippedTriangles(m.view());
  EXPECT_EQ(whole.flipped, (std::vector<uint32_t>{10, 11, 20, 21})); // A's +x face, B's -x face
  hs::BodyFlips per = hs::flippedTrianglesPerBody(m.view());
  EXPECT_EQ(per.checked, 24u);
  EXPECT_EQ(per.bodies, 2u);
  EXPECT_EQ(per.unclosed, 0u);
  EXPECT_TRUE(per.flipped.empty());
  std::swap(m.indices[2 * 3 + 1], m.indices[2 * 3 + 2]); // A's +z face, one triangle reversed
  per = hs::flippedTrianglesPerBody(m.view());
  EXPECT_EQ(per.flipped, (std::vector<uint32_t>{2}));
  EXPECT_EQ(hs::flippedTrianglesPerBody(m.view(), 2).flipped, (std::vector<uint32_t>{2}));
  EXPECT_TRUE(hs::flippedTrianglesPerBody(m.view(), 3).flipped.empty()); // 0, 3, 6, ...
}

// A box [0,10]^2 x [0,10] (body 0) whose +z face is a grid at xs with the cells in `holes` left
// open; with a tube, a tube (body 1) from the hole at cell (1, 1) up to z = 20, closed on top.
Mesh boxWithHoles(const std::vector<double>& xs, const std::set<std::pair<int, int>>& holes,
                  bool tube) {
  Mesh m;
  const int n = int(xs.size());
  std::vector<std::vector<uint32_t>> top(size_t(n), std::vector<uint32_t>(size_t(n), 0));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) top[size_t(i)][size_t(j)] = m.add(xs[size_t(i)], xs[size_t(j)], 10);
  const double cs[4][2] = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  uint32_t bottom[4];
  for (int c = 0; c < 4; ++c) bottom[c] = m.add(cs[c][0], cs[c][1], 0);
  auto quad = [&](uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
    m.tri(a, b, c);
    m.tri(a, c, d);
  };
  auto at = [&](int i, int j) { return top[size_t(i)][size_t(j)]; };
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j)
      if (!holes.count({i, j})) quad(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
  quad(bottom[0], bottom[3], bottom[2], bottom[1]); // -z
  // Sides: a fan from each bottom corner c over the top's outer edge from corner c to c + 1.
  std::vector<uint32_t> outline; // counter-clockwise seen from +z, from corner 0
  for (int i = 0; i + 1 < n; ++i) outline.push_back(at(i, 0));
  for (int j = 0; j + 1 < n; ++j) outline.push_back(at(n - 1, j));
  for (int i = n - 1; i > 0; --i) outline.push_back(at(i, n - 1));
  for (int j = n - 1; j > 0; --j) outline.push_back(at(0, j));
  const size_t side = size_t(n - 1);
  for (int c = 0; c < 4; ++c) {
    const uint32_t next_bottom = bottom[(c + 1) % 4];
    for (size_t k = 0; k < side; ++k) {
      const uint32_t a = outline[size_t(c) * side + k],
                     b = outline[(size_t(c) * side + k + 1) % outline.size()];
      m.tri(bottom[c], b, a);
      if (k + 1 == side) m.tri(bottom[c], next_bottom, b);
    }
  }
  if (tube) { // the hole's ring (bit-identical positions, body 1) up to z = 20
    const uint32_t ring[4] = {at(1, 1), at(2, 1), at(2, 2), at(1, 2)};
    uint32_t low[4], high[4];
    for (int c = 0; c < 4; ++c) {
      const float* p = &m.positions[ring[c] * 3];
      low[c] = m.add(p[0], p[1], p[2], 1);
      high[c] = m.add(p[0], p[1], 20, 1);
    }
    for (int c = 0; c < 4; ++c) quad(low[c], low[(c + 1) % 4], high[(c + 1) % 4], high[c]);
    quad(high[0], high[1], high[2], high[3]);
  }
  return m;
}

// The box with the tube: two open bodies that close each other, each capped at the shared ring;
// a reversed tube face is found. Two holes that share a corner (a boundary vertex with two
// outgoing edges, as the palm's knuckle rings share the web points) are capped with another
// body's rings when there are some, and counted as unclosed when there are none.
TEST(MeshAudit, PerBodyFlipsCloseOpenBodiesAtTheirRings) {
  Mesh m = boxWithHoles({0, 3, 7, 10}, {{1, 1}}, true);
  EXPECT_NEAR(hs::enclosedVolume(m.view()), 1000 + 160, 1e-3); // closed as a whole
  EXPECT_TRUE(hs::flippedTriangles(m.view()).flipped.empty());
  hs::BodyFlips per = hs::flippedTrianglesPerBody(m.view());
  EXPECT_EQ(per.bodies, 2u);
  EXPECT_EQ(per.unclosed, 0u);
  EXPECT_EQ(per.checked, m.indices.size() / 3);
  EXPECT_TRUE(per.flipped.empty());
  const size_t last = m.indices.size() / 3 - 1; // the tube's top, second triangle
  std::swap(m.indices[last * 3 + 1], m.indices[last * 3 + 2]);
  per = hs::flippedTrianglesPerBody(m.view());
  EXPECT_EQ(per.flipped, (std::vector<uint32_t>{uint32_t(last)}));
  const Mesh pinched = boxWithHoles({0, 3, 5, 7, 10}, {{1, 1}, {2, 2}}, false);
  // Open: the two 2 x 2 holes at z = 10 miss (1/3) z A each of the divergence sum.
  EXPECT_NEAR(hs::enclosedVolume(pinched.view()), 1000 - 2 * 10 * 4 / 3.0, 1e-3);
  per = hs::flippedTrianglesPerBody(pinched.view());
  EXPECT_EQ(per.unclosed, 1u);
}

// ---- The hand (a measurement; the product is not fault-free today) ----------------------

struct HandAudit {
  hs::SelfIntersections self;
  hs::FlippedTriangles flipped;
  double volume_cm3 = 0;
  size_t sharp90 = 0;
};

HandAudit auditPose(const hs::HandProfile& prof, const hs::Topology& topo, const float* pose,
                    size_t flip_stride) {
  const hs::PosedBatch posed = hs::posedMesh(prof, topo, pose);
  const std::vector<uint8_t> body = hs_test::vertexBodies(topo);
  const hs::AuditMesh mesh{posed.positionsOf(0, topo), topo.vertex_count, topo.indices.data(),
                           topo.triangle_count, body.data()};
  HandAudit a;
  a.self = hs::selfIntersections(mesh);
  a.flipped = hs::flippedTriangles(mesh, flip_stride);
  a.volume_cm3 = hs::enclosedVolume(mesh) / 1000;
  a.sharp90 = hs::sharpEdges(mesh, kPi / 2).edges.size();
  return a;
}

void print(const std::string& what, const HandAudit& a) {
  std::printf("    %-8s self-intersections %zu (same body %zu, cross body %zu), flipped %zu of "
              "%zu checked (winding disagrees %zu), volume %.3f cm^3, sharp > 90 deg %zu\n",
              what.c_str(), a.self.count, a.self.same_body, a.self.cross_body,
              a.flipped.flipped.size(), a.flipped.checked, a.flipped.winding_disagrees,
              a.volume_cm3, a.sharp90);
}

TEST(MeshAudit, MeasureTheHandAtRestAndInTheGestures) {
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::Topology topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
  std::printf("  default, T = %d, %zu triangles:\n", hs::kDefaultTess, topo.triangle_count);
  const HandAudit rest = auditPose(prof, topo, prof.rest.data(), 1);
  print("rest", rest);
  EXPECT_GT(rest.volume_cm3, 0);
  EXPECT_EQ(rest.flipped.checked, topo.triangle_count);
  EXPECT_TRUE(rest.flipped.flipped.empty());
  const hs::PoseBatch g = hs::readPoses(hs_test::dataFile("gestures.csv"), prof);
  for (size_t i = 0; i < g.count; ++i) print(g.ids[i], auditPose(prof, topo, g.pose(i), 10));
}

// The per-body audit on the hand: six bodies (five chains' movable parts and the palm, which the
// fingers' and the thumb's rings close), none facing into itself at rest; a triangle reversed in
// the palm's front and one in the index finger's middle bone are the two it finds.
TEST(MeshAudit, PerBodyFlipsOnTheHand) {
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::Topology topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
  const hs::PosedBatch posed = hs::posedMesh(prof, topo, prof.rest.data());
  const std::vector<uint8_t> body = hs_test::vertexBodies(topo);
  std::vector<uint32_t> indices = topo.indices;
  const hs::AuditMesh mesh{posed.positionsOf(0, topo), topo.vertex_count, indices.data(),
                           topo.triangle_count, body.data()};
  hs::BodyFlips rest = hs::flippedTrianglesPerBody(mesh);
  EXPECT_EQ(rest.bodies, 6u);
  EXPECT_EQ(rest.unclosed, 0u);
  EXPECT_EQ(rest.checked, topo.triangle_count);
  EXPECT_TRUE(rest.flipped.empty());
  const size_t per_patch = size_t(topo.grid) * size_t(topo.grid);
  std::vector<uint32_t> reversed;
  for (int slot : {HS_PALM_FRONT + 1, hs_chain_slot(1, hs_upper_patch(2))}) {
    const size_t p = size_t(topo.patchOfSlot(slot));
    size_t seen = 0; // the patch's 40th triangle: inside it, away from its edges
    for (size_t t = 0; t < topo.triangle_count; ++t)
      if (topo.indices[t * 3] / per_patch == p && ++seen == 40) {
        std::swap(indices[t * 3 + 1], indices[t * 3 + 2]);
        reversed.push_back(uint32_t(t));
        break;
      }
  }
  std::sort(reversed.begin(), reversed.end());
  ASSERT_EQ(reversed.size(), 2u);
  EXPECT_EQ(hs::flippedTrianglesPerBody(mesh).flipped, reversed);
}

} // namespace
