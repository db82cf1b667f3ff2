// Two hands in one scene (host/job/two_hands.h) against exact references: over the gestures and
// prior samples as first hands, each second hand is the mirror image of the right hand its DOFs
// pose, placed as its arrangement says (relative to the first hand's rest frame, whatever the
// first's global motion), and the two hands' meshes (T = 16) reach into each other no deeper than
// the 1 mm allowance, measured with point-to-triangle distances and a nearest-face side test
// (winding numbers where the nearest point is on an edge), not with the runs' measure.
#include "host/eval/posed_mesh.h"
#include "host/job/pipeline.h"
#include "host/job/sample.h"
#include "host/job/two_hands.h"
#include "host/model/shape.h"
#include "host/poses/pose_io.h"
#include "host/poses/sampler.h"
#include "host/render/mesh_audit.h"
#include "tests/hand_geometry_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>
#include <vector>

namespace {

using hs_test::D3;

struct Mesh {
  std::vector<D3> p;
  std::vector<uint32_t> tri;
};

// The closest point of triangle abc to p (Ericson 5.1.5), and whether it is inside the face.
D3 closestOnTriangle(D3 p, D3 a, D3 b, D3 c, bool& interior) {
  interior = false;
  const D3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = hs_test::dot(ab, ap), d2 = hs_test::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const D3 bp = p - b;
  const double d3 = hs_test::dot(ab, bp), d4 = hs_test::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const D3 cp = p - c;
  const double d5 = hs_test::dot(ab, cp), d6 = hs_test::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  interior = true;
  const double denom = 1.0 / (va + vb + vc);
  return a + (vb * denom) * ab + (vc * denom) * ac;
}

// How deep the vertices of `a` lie inside the closed mesh `b` (0: none inside), for vertices
// within 8 mm of b's surface (a uniform grid of b's triangles finds them).
double depthInside(const Mesh& a, const Mesh& b) {
  constexpr double kCell = 8;
  auto key = [&](D3 p) {
    return std::make_tuple(int(std::floor(p.x / kCell)), int(std::floor(p.y / kCell)),
                           int(std::floor(p.z / kCell)));
  };
  std::map<std::tuple<int, int, int>, std::vector<uint32_t>> grid;
  for (uint32_t t = 0; t < b.tri.size() / 3; ++t) {
    D3 lo = b.p[b.tri[3 * t]], hi = lo;
    for (int k = 1; k < 3; ++k) {
      const D3 q = b.p[b.tri[3 * t + k]];
      lo = {std::min(lo.x, q.x), std::min(lo.y, q.y), std::min(lo.z, q.z)};
      hi = {std::max(hi.x, q.x), std::max(hi.y, q.y), std::max(hi.z, q.z)};
    }
    const auto [x0, y0, z0] = key(lo);
    const auto [x1, y1, z1] = key(hi);
    for (int x = x0; x <= x1; ++x)
      for (int y = y0; y <= y1; ++y)
        for (int z = z0; z <= z1; ++z) grid[{x, y, z}].push_back(t);
  }
  std::vector<float> flat;
  for (const D3& q : b.p) flat.insert(flat.end(), {float(q.x), float(q.y), float(q.z)});
  const hs::AuditMesh bm{flat.data(), b.p.size(), b.tri.data(), b.tri.size() / 3, nullptr};
  double deepest = 0;
  for (const D3& p : a.p) {
    const auto [cx, cy, cz] = key(p);
    double best = 1e30;
    bool interior = false;
    D3 nearest{0, 0, 0};
    uint32_t face = 0;
    for (int x = cx - 1; x <= cx + 1; ++x)
      for (int y = cy - 1; y <= cy + 1; ++y)
        for (int z = cz - 1; z <= cz + 1; ++z) {
          auto it = grid.find({x, y, z});
          if (it == grid.end()) continue;
          for (uint32_t t : it->second) {
            bool in = false;
            const D3 q = closestOnTriangle(p, b.p[b.tri[3 * t]], b.p[b.tri[3 * t + 1]],
                                           b.p[b.tri[3 * t + 2]], in);
            const double d = hs_test::dist(p, q);
            if (d < best) best = d, interior = in, nearest = q, face = t;
          }
        }
    if (best > kCell || best <= deepest) continue;
    bool inside;
    if (interior) {
      const D3 n = hs_test::cross(b.p[b.tri[3 * face + 1]] - b.p[b.tri[3 * face]],
                                  b.p[b.tri[3 * face + 2]] - b.p[b.tri[3 * face]]);
      inside = hs_test::dot(p - nearest, n) < 0;
    } else {
      const double q[3] = {p.x, p.y, p.z};
      inside = hs::windingNumber(bm, q) > 0.5;
    }
    if (inside) deepest = best;
  }
  return deepest;
}

Mesh handMesh(const HsRig& rig, const hs::Topology& topo, const float* pose, bool mirror) {
  const hs::PosedBatch m = hs::posedMesh(rig, topo, pose);
  Mesh out;
  for (size_t v = 0; v < topo.vertex_count; ++v) {
    D3 p = hs_test::loadD3(m.positionsOf(0, topo) + 3 * v);
    if (mirror) p.x = -p.x;
    out.p.push_back(p);
  }
  out.tri = mirror ? topo.indices_mirrored : topo.indices;
  return out;
}

TEST(TwoHands, SecondHandsStayOutOfTheFirstAndFollowItsGlobalMotion) {
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::SecondHands second(prof, 9, hs::makePenetrationCheck(prof), hs::kPenetrationTess);
  const hs::Topology topo = hs::buildTopology(hs::kPenetrationTess, prof.rig);
  std::vector<std::vector<float>> firsts;
  const hs::PoseBatch g = hs::readPoses(hs_test::dataFile("gestures.csv"), prof);
  for (size_t i = 0; i < g.count; ++i) firsts.emplace_back(g.pose(i), g.pose(i) + hs::kNumDofs);
  hs::SamplerOptions o;
  o.count = 11;
  o.seed = 5;
  const hs::PoseSampler sampler(prof, o, hs::makePenetrationCheck(prof));
  for (size_t k = 0; k < o.count; ++k) {
    std::vector<float> p(hs::kNumDofs);
    sampler.draw(k, p.data());
    firsts.push_back(p);
  }
  // The reference sees interpenetration: the mirror image 30 mm to the side, through the palm.
  {
    std::vector<float> overlap(prof.rest.begin(), prof.rest.end());
    overlap[size_t(hs::kNumDofs - 3)] = -30; // tx of the mirror image: +30 mm in the scene
    const Mesh a = handMesh(prof.rig, topo, prof.rest.data(), false);
    const Mesh b = handMesh(prof.rig, topo, overlap.data(), true);
    EXPECT_GT(std::max(depthInside(a, b), depthInside(b, a)), 5.0);
    EXPECT_GT(second.measure(prof.rest.data(), prof.rig, overlap.data()).depth_mm, 5.0);
  }
  size_t unresolved = 0, arrangements[4] = {0, 0, 0, 0};
  double deepest = 0;
  for (size_t i = 0; i < firsts.size(); ++i) {
    const hs::SecondHand h = second.draw(i, firsts[i].data(), prof.rig);
    ++arrangements[int(h.arrangement)];
    if (h.unresolved) {
      ++unresolved;
      continue;
    }
    EXPECT_LE(h.penetration_mm, 1.0) << i;
    const Mesh a = handMesh(prof.rig, topo, firsts[i].data(), false);
    const Mesh b = handMesh(prof.rig, topo, h.dofs, true);
    const double d = std::max(depthInside(a, b), depthInside(b, a));
    EXPECT_LE(d, 1.0 + 1e-3) << "pose " << i << " ("
                             << hs::handArrangementNames()[size_t(h.arrangement)] << ")";
    deepest = std::max(deepest, d);
    // The same second hand relative to the first, whatever the first's global motion: the
    // first at rest gives the second's rest-frame placement, which the first's motion moves.
    std::vector<float> at_rest = firsts[i];
    for (int k = 0; k < 6; ++k) at_rest[size_t(hs::kNumDofs - 6 + k)] = 0;
    const hs::SecondHand r = second.draw(i, at_rest.data(), prof.rig);
    ASSERT_EQ(r.arrangement, h.arrangement);
    if (r.attempts != h.attempts) continue; // another attempt was accepted: another draw
    const Mesh ra = handMesh(prof.rig, topo, at_rest.data(), false);
    const Mesh rb = handMesh(prof.rig, topo, r.dofs, true);
    // Rigid: distances between the two hands' keypoints-like vertices agree.
    for (size_t v = 0; v < topo.vertex_count; v += 997)
      for (size_t w = 0; w < topo.vertex_count; w += 1009)
        ASSERT_NEAR(hs_test::dist(a.p[v], b.p[w]), hs_test::dist(ra.p[v], rb.p[w]), 0.05)
            << "pose " << i;
  }
  // A first hand of a sampled shape is measured with its own rig: the exact reference holds
  // against that hand too.
  {
    hs::SamplerOptions so;
    so.count = 6;
    so.seed = 12;
    so.shapes = hs::ShapeMode::kSample;
    const hs::PoseSampler shaped(prof, so, hs::makePenetrationCheck(prof));
    for (size_t k = 0; k < so.count; ++k) {
      float pose[hs::kNumDofs], shape[hs::kShapeDims];
      shaped.draw(k, pose, shape);
      const HsRig rig = hs::shapedRig(prof, shape);
      const hs::SecondHand h = second.draw(100 + k, pose, rig);
      if (h.unresolved) continue;
      const Mesh a = handMesh(rig, topo, pose, false);
      const Mesh b = handMesh(prof.rig, topo, h.dofs, true);
      EXPECT_LE(std::max(depthInside(a, b), depthInside(b, a)), 1.0 + 1e-3) << "shaped " << k;
    }
  }
  std::printf("  %zu second hands (facing %zu, stacked %zu, side %zu, crossing %zu): %zu "
              "unresolved, the rest at most %.3f mm into each other\n",
              firsts.size(), arrangements[0], arrangements[1], arrangements[2], arrangements[3],
              unresolved, deepest);
  EXPECT_LE(unresolved * 10, firsts.size());
  for (size_t a : arrangements) EXPECT_GT(a, 0u);
}

} // namespace
