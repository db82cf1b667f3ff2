// Mesh-level properties of the tessellated hand: no cracks, closed 2-manifold after merging
// bit-identical vertices, consistent outward winding, positive enclosed volume.
#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/random_poses.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace {

struct Mesh {
  std::vector<float> pos, nrm;
};

Mesh meshFor(const hs::HandProfile& prof, const hs::Topology& topo, const float* pose_file_units) {
  hs::PosedBatch hand = hs::posedMesh(prof, topo, pose_file_units);
  Mesh m;
  m.pos = std::move(hand.positions);
  m.nrm = std::move(hand.normals);
  return m;
}

// Random pose `trial` of `seed` inside the profile's limits (hs::randomPoses), global rotation
// included, translation within +-50 mm.
std::vector<float> randomPose(const hs::HandProfile& prof, uint64_t seed, int trial) {
  hs::RandomPoseRange range;
  range.max_translation_mm = 50;
  std::vector<float> pose(HS_NUM_DOFS);
  hs::randomPoses(pose.data(), prof, seed, size_t(trial), 1, range);
  return pose;
}

// Merge vertices with bit-identical positions; returns the representative index per vertex.
std::vector<uint32_t> mergeIdentical(const std::vector<float>& pos) {
  std::map<std::array<uint32_t, 3>, uint32_t> seen;
  std::vector<uint32_t> rep(pos.size() / 3);
  for (size_t v = 0; v < rep.size(); ++v) {
    std::array<uint32_t, 3> key;
    std::memcpy(key.data(), &pos[v * 3], 12);
    rep[v] = seen.emplace(key, uint32_t(v)).first->second;
  }
  return rep;
}

struct ClosureReport {
  size_t boundary_edges = 0, nonmanifold_edges = 0, misoriented_edges = 0;
  double volume = 0;
};

ClosureReport checkClosure(const hs::Topology& topo, const Mesh& m) {
  std::vector<uint32_t> rep = mergeIdentical(m.pos);
  // Directed edge counts: a closed, consistently oriented manifold has every directed edge once
  // and its reverse once.
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  ClosureReport r;
  for (size_t t = 0; t < topo.triangle_count; ++t) {
    uint32_t v[3];
    for (int k = 0; k < 3; ++k) v[k] = rep[topo.indices[t * 3 + k]];
    for (int k = 0; k < 3; ++k) directed[{v[k], v[(k + 1) % 3]}]++;
    const float* a = &m.pos[v[0] * 3];
    const float* b = &m.pos[v[1] * 3];
    const float* c = &m.pos[v[2] * 3];
    // Signed volume of the tetrahedron (origin, a, b, c).
    r.volume += (double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) -
                 double(a[1]) * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
                 double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0])) /
                6.0;
  }
  for (const auto& [edge, count] : directed) {
    auto rev = directed.find({edge.second, edge.first});
    int back = rev == directed.end() ? 0 : rev->second;
    if (count > 1) r.misoriented_edges++;
    if (back == 0)
      r.boundary_edges++;
    else if (count != 1 || back != 1)
      r.nonmanifold_edges++;
  }
  return r;
}

class MeshClosure : public ::testing::TestWithParam<std::tuple<const char*, int>> {};

TEST_P(MeshClosure, ClosedManifoldOutwardPositiveVolume) {
  auto [profile_name, tess] = GetParam();
  hs::HandProfile prof = hs::loadProfile(profile_name);
  hs::Topology topo = hs::buildTopology(tess, prof.rig);
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<float> pose = trial == 0 ? std::vector<float>(prof.rest.begin(), prof.rest.end())
                                         : randomPose(prof, 1234, trial);
    Mesh m = meshFor(prof, topo, pose.data());
    ClosureReport r = checkClosure(topo, m);
    EXPECT_EQ(r.boundary_edges, 0u) << profile_name << " T=" << tess << " trial " << trial;
    EXPECT_EQ(r.nonmanifold_edges, 0u) << profile_name << " T=" << tess << " trial " << trial;
    EXPECT_EQ(r.misoriented_edges, 0u) << profile_name << " T=" << tess << " trial " << trial;
    // A hand is a few hundred cm^3; the union of overlapping chains is larger than that but of
    // that order. Positive means the winding is outward.
    EXPECT_GT(r.volume, 1.0e5) << profile_name << " T=" << tess << " trial " << trial;
    EXPECT_LT(r.volume, 2.0e6) << profile_name << " T=" << tess << " trial " << trial;
  }
}

INSTANTIATE_TEST_SUITE_P(Profiles, MeshClosure,
                         ::testing::Combine(::testing::Values("default", "paper", "tubes"),
                                            ::testing::Values(2, 4, 8, 16)),
                         [](const auto& info) {
                           return std::string(std::get<0>(info.param)) + "_T" +
                                  std::to_string(std::get<1>(info.param));
                         });

// Every referenced vertex's analytic normal agrees with the winding of the triangles around it.
TEST(MeshNormals, AgreeWithTriangleWinding) {
  hs::HandProfile prof = hs::loadProfile("default");
  hs::Topology topo = hs::buildTopology(8, prof.rig);
  std::vector<float> pose = randomPose(prof, 99, 0);
  Mesh m = meshFor(prof, topo, pose.data());
  size_t disagreements = 0;
  for (size_t t = 0; t < topo.triangle_count; ++t) {
    const uint32_t* v = &topo.indices[t * 3];
    float e1[3], e2[3], fn[3];
    for (int k = 0; k < 3; ++k) {
      e1[k] = m.pos[v[1] * 3 + k] - m.pos[v[0] * 3 + k];
      e2[k] = m.pos[v[2] * 3 + k] - m.pos[v[0] * 3 + k];
    }
    fn[0] = e1[1] * e2[2] - e1[2] * e2[1];
    fn[1] = e1[2] * e2[0] - e1[0] * e2[2];
    fn[2] = e1[0] * e2[1] - e1[1] * e2[0];
    for (int k = 0; k < 3; ++k) {
      const float* n = &m.nrm[v[k] * 3];
      if (fn[0] * n[0] + fn[1] * n[1] + fn[2] * n[2] <= 0) disagreements++;
    }
  }
  EXPECT_EQ(disagreements, 0u);
}

} // namespace
