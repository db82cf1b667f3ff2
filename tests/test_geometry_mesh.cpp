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

TEST(Topology, CountsAndPartIds) {
  // Counted by hand from the layouts (kernels/hand_model.h, host/model/topology.h):
  //   tubes (paper, tubes): 5 chains x (4 bones + tip cap + wrist cap) x 2 = 60 patches, 20 apex
  //   rows; sheet (default): 4 fingers x (3 bones + tip) x 2 + thumb (2 bones + tip) x 2 x 2
  //   halves + 2 palm rows x 8 columns + 4 collar + 8 forearm + 8 dome = 80 patches, 8 finger
  //   tip-cap + 4 thumb tip-cap + 8 dome apex rows = 20; sheet without a forearm: 72 patches.
  // A quad gives 2 triangles, less the degenerate one on an apex row.
  hs::HandProfile no_forearm = hs::loadProfile("default");
  no_forearm.rig.forearm_length = 0.0f;
  const hs::HandProfile paper = hs::loadProfile("paper"), tubes = hs::loadProfile("tubes"),
                        sheet = hs::loadProfile("default");
  const struct {
    const HsRig* rig;
    size_t patches, apex_rows;
  } cases[] = {
      {&paper.rig, 60, 20}, {&tubes.rig, 60, 20}, {&sheet.rig, 80, 20}, {&no_forearm.rig, 72, 20}};
  for (const auto& c : cases)
    for (int tess : {2, 3, 8, 16}) {
      hs::Topology topo = hs::buildTopology(tess, *c.rig);
      size_t g = size_t(tess) + 1, t = size_t(tess);
      EXPECT_EQ(topo.patches.size(), c.patches);
      EXPECT_EQ(topo.vertex_count, c.patches * g * g);
      EXPECT_EQ(topo.triangle_count, 2 * c.patches * t * t - c.apex_rows * t);
      for (uint32_t i : topo.indices) EXPECT_LT(i, topo.vertex_count);
      EXPECT_EQ(topo.part_ids.size(), topo.vertex_count);
      for (uint8_t p : topo.part_ids) {
        EXPECT_GE(p, 1);
        EXPECT_LT(p, hs::partNames().size());
      }
    }
}

// The patch table's slots are the kernel's named slots (kernels/hs_layout.h): each slot at
// most once and inside the nets; a bone's, cap's or collar half's bottom is hs_bottom_of its
// upper patch; a bone's patches
// are hs_chain_slot(chain, hs_upper_patch(b)) and its bottom; the thumb's second halves are
// hs_thumb_half of their first halves' cut index; collapse as hs_patch_collapse says.
TEST(Topology, SlotsAreTheKernelsNamedSlots) {
  for (const char* profile : {"default", "paper", "tubes"}) {
    SCOPED_TRACE(profile);
    const hs::Topology topo = hs::buildTopology(4, hs::loadProfile(profile).rig);
    std::map<int, const hs::PatchInfo*> by_slot;
    for (const hs::PatchInfo& p : topo.patches) {
      ASSERT_GE(p.slot, 0);
      ASSERT_LT(p.slot, HS_NUM_PATCHES);
      EXPECT_TRUE(by_slot.emplace(p.slot, &p).second) << "slot " << p.slot << " twice";
      EXPECT_EQ(p.collapse, hs_patch_collapse(p.slot)) << p.bone;
    }
    for (const hs::PatchInfo& p : topo.patches) {
      const bool half2 = p.bone.size() > 6 && p.bone.compare(p.bone.size() - 6, 6, "_half2") == 0;
      const bool collar = p.slot >= HS_COLLAR && p.slot < HS_COLLAR + 4;
      if (std::string(p.side) == "upper" && !half2 && (p.slot < HS_PALM_BACK || collar)) {
        // Bones, caps and collar halves: the bottom patch follows (the palm's rows are columns
        // of a sheet: HS_PALM_BACK + k over HS_PALM_FRONT + k).
        auto bottom = by_slot.find(hs_bottom_of(p.slot));
        ASSERT_NE(bottom, by_slot.end()) << p.bone;
        EXPECT_EQ(bottom->second->bone, p.bone);
        EXPECT_STREQ(bottom->second->side, "bottom");
      }
      const int b = p.bone_index - p.chain * HS_BONES_PER_CHAIN;
      const bool bone_patch = p.slot < HS_PALM_BACK && !half2 && p.from != p.to &&
                              p.bone.find("_wrist") == std::string::npos;
      if (bone_patch) {
        const int upper = hs_chain_slot(p.chain, hs_upper_patch(b));
        EXPECT_EQ(p.slot, std::string(p.side) == "upper" ? upper : hs_bottom_of(upper)) << p.bone;
      }
      if (half2) {
        const int first = hs_first_half_slot(p.slot);
        ASSERT_NE(by_slot.count(first), 0u) << p.bone;
        EXPECT_EQ(by_slot[first]->bone + "_half2", p.bone);
        EXPECT_EQ(p.slot, hs_thumb_half(first - hs_thumb_cut(0)));
      }
    }
  }
}

} // namespace

namespace {

double segmentDistance(const double* p0, const double* p1, const double* q0, const double* q1) {
  // Closest points of two segments, sampled densely enough for a 0.01 mm answer.
  double best = 1e30;
  for (int a = 0; a <= 200; ++a) {
    double s = a / 200.0, p[3];
    for (int k = 0; k < 3; ++k) p[k] = p0[k] + s * (p1[k] - p0[k]);
    double d[3], e[3];
    for (int k = 0; k < 3; ++k) d[k] = q1[k] - q0[k], e[k] = p[k] - q0[k];
    double len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    double t = std::clamp((e[0] * d[0] + e[1] * d[1] + e[2] * d[2]) / len2, 0.0, 1.0);
    double dist2 = 0;
    for (int k = 0; k < 3; ++k) dist2 += std::pow(p[k] - (q0[k] + t * d[k]), 2);
    best = std::min(best, std::sqrt(dist2));
  }
  return best;
}

// Neighbouring fingers of the default profile do not interpenetrate at rest. At rest every
// finger bone lies in the y = 0 plane with n = +y, and by the convex-hull property each patch
// lies within |e-offset| <= w of its bone axis (the fingertip dome within the axis extended by
// the cap length), so axis distance >= w_a + w_b (w the larger of a bone's and its
// neighbours' half-widths, for the joint rows) rules out contact. The MCP joint row is shared
// with the metacarpal and belongs to the palm, where the tubes overlap by design.
TEST(DefaultProfile, NeighbouringFingersDoNotTouchAtRest) {
  hs::HandProfile prof = hs::loadProfile("default");
  float dof[HS_NUM_DOFS];
  hs::poseToKernelUnits(dof, prof.rest.data());
  HsSkeleton sk;
  hs_skeleton(&prof.rig, dof, &sk);
  auto axis = [&](int c, int b, double* p0, double* p1) {
    const HsBone& bone = sk.bone[c * 4 + b];
    double len = bone.length + (b == 3 ? prof.rig.tip_cap[c] : 0.0f);
    double s[3] = {bone.start.x, bone.start.y, bone.start.z}, d[3] = {bone.d.x, bone.d.y, bone.d.z};
    for (int k = 0; k < 3; ++k) p0[k] = s[k], p1[k] = s[k] + len * d[k];
  };
  auto width = [&](int c, int b) {
    float w = prof.rig.half_width[c][b];
    if (b > 1) w = std::max(w, prof.rig.half_width[c][b - 1]);
    if (b < 3) w = std::max(w, prof.rig.half_width[c][b + 1]);
    return double(w);
  };
  for (int c = 1; c + 1 < HS_NUM_CHAINS; ++c)
    for (int a = 1; a < 4; ++a)
      for (int b = 1; b < 4; ++b) {
        double p0[3], p1[3], q0[3], q1[3];
        axis(c, a, p0, p1);
        axis(c + 1, b, q0, q1);
        EXPECT_GE(segmentDistance(p0, p1, q0, q1), width(c, a) + width(c + 1, b))
            << hs::chainNames()[c] << " bone " << a << " vs " << hs::chainNames()[c + 1] << " bone "
            << b;
      }
}

} // namespace
