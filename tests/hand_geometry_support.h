// Geometry helpers of the hand-shape tests (knuckles, palm, penetration): closest distance to a
// triangle, solid angles, normal orientation reports and joint sweeps. Inline: the test files
// (tests/unit, tests/e2e) are linked into one binary.
#pragma once

#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/render/mesh_audit.h"
#include "tests/test_support.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace hs_test {

inline const char* const kChainNames[5] = {"thumb", "index", "middle", "ring", "little"};

inline D3 loadD3(const float* p) {
  return {p[0], p[1], p[2]};
}

// Flexion DOF of movable bone b (1..3) of chain c: it turns the joint at the bone's start.
inline std::string flexDof(int chain, int bone) {
  static const char* const finger[3] = {"_mcp_flex", "_pip_flex", "_dip_flex"};
  static const char* const thumb[3] = {"_cmc_flex", "_mcp_flex", "_ip_flex"};
  return std::string(kChainNames[chain]) + (chain == 0 ? thumb : finger)[bone - 1];
}

// Closest distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
inline double pointTriangleDistance(D3 p, D3 a, D3 b, D3 c) {
  D3 ab = b - a, ac = c - a, ap = p - a;
  double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return dist(p, a);
  D3 bp = p - b;
  double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return dist(p, b);
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return dist(p, a + (d1 / (d1 - d3)) * ab);
  D3 cp = p - c;
  double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return dist(p, c);
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return dist(p, a + (d2 / (d2 - d6)) * ac);
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return dist(p, b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b));
  double denom = 1.0 / (va + vb + vc);
  return dist(p, a + (vb * denom) * ab + (vc * denom) * ac);
}

// Solid angle of triangle abc seen from p (Van Oosterom and Strackee), signed by winding.
inline double solidAngle(D3 p, D3 a, D3 b, D3 c) {
  D3 x = a - p, y = b - p, z = c - p;
  double lx = norm(x), ly = norm(y), lz = norm(z);
  double num = dot(x, cross(y, z));
  double den = lx * ly * lz + dot(x, y) * lz + dot(y, z) * lx + dot(z, x) * ly;
  return 2.0 * std::atan2(num, den);
}

struct JointReport {
  double depth = 0;   // distance from the joint centre to the surface, mm
  double winding = 0; // generalized winding number of the surface about the joint (1: inside)
};

// A joint centre against the whole hand's mesh (one closed surface with the palm sheet), or
// against the triangles for which `keep(t)` holds.
template <class Keep>
JointReport jointInMesh(const hs::Topology& topo, const hs::PosedBatch& hand, int joint,
                        Keep&& keep) {
  const D3 j = loadD3(hand.jointsOf(0) + joint * 3);
  JointReport r;
  r.depth = 1e30;
  double omega = 0;
  for (size_t t = 0; t < topo.triangle_count; ++t) {
    if (!keep(t)) continue;
    const uint32_t* v = &topo.indices[t * 3];
    D3 a = loadD3(&hand.positions[v[0] * 3]), b = loadD3(&hand.positions[v[1] * 3]),
       c = loadD3(&hand.positions[v[2] * 3]);
    r.depth = std::min(r.depth, pointTriangleDistance(j, a, b, c));
    omega += solidAngle(j, a, b, c);
  }
  r.winding = omega / (4 * 3.14159265358979323846);
  return r;
}
inline JointReport jointInHand(const hs::Topology& topo, const hs::PosedBatch& hand, int joint) {
  return jointInMesh(topo, hand, joint, [](size_t) { return true; });
}

// Enclosed volume of the whole (closed) mesh, divergence theorem, mm^3.
inline double meshVolume(const hs::Topology& topo, const hs::PosedBatch& hand) {
  double volume = 0;
  for (size_t t = 0; t < topo.triangle_count; ++t) {
    const uint32_t* v = &topo.indices[t * 3];
    volume += dot(loadD3(&hand.positions[v[0] * 3]),
                  cross(loadD3(&hand.positions[v[1] * 3]), loadD3(&hand.positions[v[2] * 3]))) /
              6.0;
  }
  return volume;
}

struct NormalReport {
  size_t inward_vertices = 0;   // analytic normal against the area-weighted face normals
  size_t flipped_triangles = 0; // winding normal against the mean of its vertices' normals
};

inline NormalReport checkNormals(const hs::Topology& topo, const hs::PosedBatch& hand) {
  std::vector<D3> area_normal(topo.vertex_count);
  NormalReport r;
  for (size_t t = 0; t < topo.triangle_count; ++t) {
    const uint32_t* v = &topo.indices[t * 3];
    D3 a = loadD3(&hand.positions[v[0] * 3]), b = loadD3(&hand.positions[v[1] * 3]),
       c = loadD3(&hand.positions[v[2] * 3]);
    D3 fn = cross(b - a, c - a); // |fn| = twice the area
    D3 mean = loadD3(&hand.normals[v[0] * 3]) + loadD3(&hand.normals[v[1] * 3]) +
              loadD3(&hand.normals[v[2] * 3]);
    if (norm(fn) > 1e-9 && dot(fn, mean) <= 0) r.flipped_triangles++;
    for (int k = 0; k < 3; ++k) area_normal[v[k]] = area_normal[v[k]] + fn;
  }
  for (size_t i = 0; i < topo.vertex_count; ++i) {
    if (norm(area_normal[i]) < 1e-9) continue; // not referenced (welded apex copies)
    if (dot(area_normal[i], loadD3(&hand.normals[i * 3])) <= 0) r.inward_vertices++;
  }
  return r;
}

// Joint sweeps: every movable joint of every chain from its lower to its upper limit in 5 deg
// steps, the rest of the hand at rest.
template <class Fn> void sweepJoints(const hs::HandProfile& prof, Fn&& visit) {
  for (int c = 0; c < 5; ++c)
    for (int b = 1; b <= 3; ++b) {
      const int dof = hs::findDof(flexDof(c, b));
      const hs::DofLimit lim = prof.limits[size_t(dof)];
      for (double angle = lim.lo;; angle += 5) {
        angle = std::min(angle, double(lim.hi));
        std::vector<float> pose(prof.rest.begin(), prof.rest.end());
        pose[size_t(dof)] = float(angle);
        visit(c, b, angle, pose);
        if (angle >= lim.hi) break;
      }
    }
}

// The local half-thickness at the joint between bones b - 1 and b of chain c: the thinner of
// the two bones' half-heights and half-widths.
inline double jointHalfThickness(const hs::HandProfile& prof, int c, int b) {
  const HsRig& rig = prof.rig;
  return std::min({rig.half_height[c][b - 1], rig.half_height[c][b], rig.half_width[c][b - 1],
                   rig.half_width[c][b]});
}

// Each vertex's body (the patch's HsPatch body: a chain's movable part or the palm), as
// hs::AuditMesh takes it: the exact audit tells crossings within one body from contacts.
inline std::vector<uint8_t> vertexBodies(const hs::Topology& topo) {
  std::vector<uint8_t> body(topo.vertex_count);
  const size_t per_patch = size_t(topo.grid) * size_t(topo.grid);
  for (size_t v = 0; v < topo.vertex_count; ++v)
    body[v] = uint8_t(topo.patches[v / per_patch].body);
  return body;
}

struct SelfAudit {
  size_t same_body = 0; // crossing triangle pairs within one body (hs::selfIntersections)
  size_t flipped = 0;   // triangles facing into the volume (hs::flippedTriangles; 0: unchecked)
  size_t inward = 0;    // triangles facing into their own body (hs::flippedTrianglesPerBody,
                        // every triangle; 0: unchecked)
  size_t unclosed = 0;  // bodies that audit could not close
};

// The exact audit of one pose of `rig`: triangle pairs of one body that cross; with
// flip_stride > 0, every flip_stride-th triangle checked for facing into the whole volume; with
// `inward`, every triangle checked for facing into its own body (contacts with other bodies do
// not count; folds do).
inline SelfAudit auditSelf(const HsRig& rig, const hs::Topology& topo,
                           const std::vector<uint8_t>& bodies, const float* pose,
                           size_t flip_stride, bool inward = false) {
  const hs::PosedBatch posed = hs::posedMesh(rig, topo, pose);
  const hs::AuditMesh mesh{posed.positionsOf(0, topo), topo.vertex_count, topo.indices.data(),
                           topo.triangle_count, bodies.data()};
  SelfAudit a;
  a.same_body = hs::selfIntersections(mesh, 0).same_body;
  if (flip_stride) a.flipped = hs::flippedTriangles(mesh, flip_stride).flipped.size();
  if (inward) {
    const hs::BodyFlips f = hs::flippedTrianglesPerBody(mesh);
    a.inward = f.flipped.size();
    a.unclosed = f.unclosed;
  }
  return a;
}

} // namespace hs_test
