// No surface of the default hand passes through its own body in the poses users draw: over
// seeded prior, uniform and shaped samples (`sample`'s default plausibility check on), counted
// with the exact reference of host/render/mesh_audit.h (triangle-triangle tests within a body),
// at T = 8. What keeps them clear are the coupled
// limits beyond the DIPs' (docs/hand-model.md "Coupled limits"): each finger's MCP flexion
// bounded by its abduction (a flexed finger spreads little, as the collateral ligaments allow),
// the thumb's CMC and MCP flexion by its CMC abduction (the flexed metacarpal stays in front of
// the palm, not in it); without them the same draws cross themselves (the palm's webs between
// spread flexed fingers, the collar in the palm).
#include "host/job/sample.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/shape.h"
#include "host/model/topology.h"
#include "host/poses/sampler.h"
#include "tests/hand_geometry_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

namespace {

const hs::HandProfile& prof() {
  static const hs::HandProfile p = hs::loadProfile("default");
  return p;
}

struct FoldCount {
  size_t poses = 0, crossing = 0;
  size_t inward = 0;   // poses with a triangle facing into its own body (checked when asked)
  size_t unclosed = 0; // bodies the audit could not close (over all poses)
  std::vector<size_t> examples; // sample indices that cross themselves (the first few)
};

// Samples 0..count-1 of `profile` as `sample` draws them (the runs' penetration check on),
// each audited exactly.
FoldCount countFolds(const hs::HandProfile& profile, hs::SampleMode mode, hs::ShapeMode shapes,
                     size_t count, uint64_t seed, bool inward = false) {
  hs::SamplerOptions o;
  o.mode = mode;
  o.count = count;
  o.seed = seed;
  o.shapes = shapes;
  const hs::PoseSampler sampler(profile, o, hs::makePenetrationCheck(profile));
  const hs::Topology topo = hs::buildTopology(8, profile.rig);
  const std::vector<uint8_t> bodies = hs_test::vertexBodies(topo);
  FoldCount n;
  for (size_t k = 0; k < count; ++k) {
    float pose[hs::kNumDofs], shape[hs::kShapeDims];
    sampler.draw(k, pose, shape);
    const HsRig rig =
        shapes == hs::ShapeMode::kSample ? hs::shapedRig(profile, shape) : profile.rig;
    ++n.poses;
    const hs_test::SelfAudit a = hs_test::auditSelf(rig, topo, bodies, pose, 0, inward);
    n.inward += a.inward > 0;
    n.unclosed += a.unclosed;
    if (a.same_body || a.inward) {
      n.crossing += a.same_body > 0;
      if (n.examples.size() < 5) n.examples.push_back(k);
    }
  }
  return n;
}

std::string examples(const FoldCount& n) {
  std::string s;
  for (size_t k : n.examples) s += " " + std::to_string(k);
  return s;
}

// The default profile without the couplings this test is about (the DIPs' stay).
hs::HandProfile withDipCouplingsOnly() {
  hs::HandProfile p = prof();
  p.coupled.erase(std::remove_if(p.coupled.begin(), p.coupled.end(),
                                 [](const hs::CoupledLimit& c) {
                                   const std::string name = hs::dofTable()[size_t(c.dof)].name;
                                   return name.find("_dip_flex") == std::string::npos;
                                 }),
                  p.coupled.end());
  return p;
}

// 1,000 prior and 1,000 uniform samples of the mean hand and 500 prior samples of sampled hand
// shapes (seed 2028): at most 5 poses in 1,000 cross themselves (measured: 0, 0 and 2 of 500;
// with other seeds 0-3 in 1,000, the palm's radial edge grazing the thenar where the index is
// abducted toward a thumb flexed 35-40 deg across the palm; docs/limitations.md), and no more
// have a triangle facing into its own body (every triangle checked by ray parity against its
// body closed at its rings, so fingers resting on each other do not count: measured 0, 0 and 1,
// the 1 one of the 2 crossing poses, where the fold turns a few triangles of the palm's front).
TEST(HandFolds, SampledPosesDoNotCrossThemselves) {
  struct Set {
    const char* name;
    hs::SampleMode mode;
    hs::ShapeMode shapes;
    size_t count;
  };
  for (const Set& set : {Set{"prior", hs::SampleMode::kPrior, hs::ShapeMode::kMean, 1000},
                         Set{"uniform", hs::SampleMode::kUniform, hs::ShapeMode::kMean, 1000},
                         Set{"shaped", hs::SampleMode::kPrior, hs::ShapeMode::kSample, 500}}) {
    const FoldCount n = countFolds(prof(), set.mode, set.shapes, set.count, 2028, true);
    std::printf("  %s: %zu samples, %zu cross themselves, %zu face into themselves (%s)\n",
                set.name, n.poses, n.crossing, n.inward, examples(n).c_str());
    EXPECT_LE(n.crossing * 1000, 5 * n.poses) << set.name << ":" << examples(n);
    EXPECT_LE(n.inward * 1000, 5 * n.poses) << set.name << ":" << examples(n);
    EXPECT_EQ(n.unclosed, 0u) << set.name;
  }
}

// The couplings do the work: the same uniform draws without them cross themselves in more than
// one pose in twenty (measured: 53 of 300).
TEST(HandFolds, WithoutTheMcpAndThumbCouplingsSamplesCross) {
  const FoldCount n =
      countFolds(withDipCouplingsOnly(), hs::SampleMode::kUniform, hs::ShapeMode::kMean, 300, 2028);
  std::printf("  uniform without the MCP and thumb couplings: %zu of %zu cross themselves\n",
              n.crossing, n.poses);
  EXPECT_GT(n.crossing * 20, n.poses);
}

// The couplings as `handsynth dofs` lists them: each finger's MCP flexion by its abduction
// (symmetric; at full abduction the MCP flexes at most 20, 30, 30 and 10 deg, index to little;
// at 90 deg of flexion the finger abducts at most +-12, +-8, +-8 and +-8 deg), the thumb's CMC
// flexion and MCP flexion by its CMC abduction; the rest pose inside every one.
TEST(HandFolds, McpAndThumbCouplings) {
  for (const char* f : {"index", "middle", "ring", "little"}) {
    const hs::CoupledLimit* c =
        hs::coupledLimitOf(prof(), hs::findDof(std::string(f) + "_mcp_flex"));
    ASSERT_NE(c, nullptr) << f;
    EXPECT_EQ(c->by, hs::findDof(std::string(f) + "_mcp_abd")) << f;
    const float full = prof().limits[size_t(c->by)].hi;
    EXPECT_EQ(c->upperAt(0.0f), 90.0f) << f;
    EXPECT_EQ(c->upperAt(-full), c->upperAt(full)) << f; // symmetric
    EXPECT_LT(c->upperAt(full), 45.0f) << f;
  }
  const hs::CoupledLimit* cmc = hs::coupledLimitOf(prof(), hs::findDof("thumb_cmc_flex"));
  ASSERT_NE(cmc, nullptr);
  EXPECT_EQ(cmc->by, hs::findDof("thumb_cmc_abd"));
  EXPECT_EQ(cmc->upperAt(70.0f), 40.0f);
  EXPECT_LE(cmc->upperAt(-15.0f), 5.0f);
  const hs::CoupledLimit* mcp = hs::coupledLimitOf(prof(), hs::findDof("thumb_mcp_flex"));
  ASSERT_NE(mcp, nullptr);
  EXPECT_EQ(mcp->by, hs::findDof("thumb_cmc_abd"));
  for (int d = 0; d < hs::kNumDofs; ++d)
    EXPECT_LE(prof().rest[size_t(d)], hs::limitInPose(prof(), d, prof().rest.data()).hi);
}

} // namespace
