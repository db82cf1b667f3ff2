// OpenCL (PoCL) vs oneTBB agreement, and the fallback rules. Skips with a message when no
// OpenCL device exists, unless HANDSYNTH_REQUIRE_OPENCL=1 (set by .ci/run), where a missing
// device is a failure.
#include "host/eval/cl_evaluator.h"
#include "host/eval/evaluator.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/shape.h"
#include "host/model/topology.h"
#include "host/poses/random_poses.h"
#include "host/util/error.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

namespace {

// Random poses inside the profile's limits (hs::randomPoses, translation within +-100 mm),
// kernel units.
std::vector<float> randomPoses(const hs::HandProfile& prof, size_t count, unsigned seed) {
  hs::RandomPoseRange range;
  range.max_translation_mm = 100;
  const std::vector<float> file_units = hs::randomPoses(prof, seed, count, range);
  std::vector<float> out(count * HS_NUM_DOFS);
  for (size_t p = 0; p < count; ++p)
    hs::poseToKernelUnits(&out[p * HS_NUM_DOFS], &file_units[p * HS_NUM_DOFS]);
  return out;
}

constexpr float kPositionTolMm = 1e-3f; // documented in the README
constexpr float kNormalTol = 1e-4f;

class BackendAgreement : public ::testing::TestWithParam<std::tuple<const char*, int>> {};

TEST_P(BackendAgreement, ControlPointsVerticesNormalsAgree) {
  SKIP_WITHOUT_OPENCL();
  auto [profile_name, tess] = GetParam();
  hs::HandProfile prof = hs::loadProfile(profile_name);
  hs::Topology topo = hs::buildTopology(tess, prof.rig);
  const size_t count = 37; // not a multiple of any work-group size
  std::vector<float> dofs = randomPoses(prof, count, 17u + unsigned(tess));

  std::vector<float> ctrl_tbb(count * hs::kCtrlFloatsPerPose), ctrl_cl(ctrl_tbb.size());
  std::vector<float> joints_tbb(count * hs::kJointFloatsPerPose), joints_cl(joints_tbb.size());
  std::unique_ptr<hs::Evaluator> tbb = hs::makeTbbEvaluator(hs::borrowTopology(topo));
  tbb->controlNets(ctrl_tbb.data(), joints_tbb.data(), prof.rig, dofs.data(), count);
  std::unique_ptr<hs::ClEvaluator> cl_owner =
      hs::makeClEvaluator(hs::defaultClDevice(), hs::borrowTopology(topo));
  hs::ClEvaluator& cl = *cl_owner;
  cl.controlNets(ctrl_cl.data(), joints_cl.data(), prof.rig, dofs.data(), count);
  float worst_ctrl = 0, worst_joint = 0;
  for (size_t i = 0; i < ctrl_tbb.size(); ++i)
    worst_ctrl = std::max(worst_ctrl, std::fabs(ctrl_tbb[i] - ctrl_cl[i]));
  for (size_t i = 0; i < joints_tbb.size(); ++i)
    worst_joint = std::max(worst_joint, std::fabs(joints_tbb[i] - joints_cl[i]));
  size_t ctrl_diffs = 0;
  for (size_t i = 0; i < ctrl_tbb.size(); ++i) ctrl_diffs += ctrl_tbb[i] != ctrl_cl[i];
  RecordProperty("control_floats_differing", std::to_string(ctrl_diffs));
  std::printf("  control floats differing: %zu of %zu, worst %g mm\n", ctrl_diffs, ctrl_tbb.size(),
              double(worst_ctrl));
  EXPECT_LE(worst_ctrl, kPositionTolMm);
  EXPECT_LE(worst_joint, kPositionTolMm);

  // Surfaces: each back end from its own control nets (the whole pipeline), and the OpenCL
  // evaluator from the same nets as oneTBB (the evaluation stage alone).
  std::vector<float> pos_tbb(count * topo.vertex_count * 3), nrm_tbb(pos_tbb.size());
  std::vector<float> pos_cl(pos_tbb.size()), nrm_cl(pos_tbb.size());
  std::vector<float> pos_cl_same(pos_tbb.size()), nrm_cl_same(pos_tbb.size());
  tbb->surfaces(pos_tbb.data(), nrm_tbb.data(), ctrl_tbb.data(), count);
  cl.surfaces(pos_cl.data(), nrm_cl.data(), ctrl_cl.data(), count);
  cl.surfaces(pos_cl_same.data(), nrm_cl_same.data(), ctrl_tbb.data(), count);
  float worst_pos = 0, worst_nrm = 0, worst_pos_same = 0, worst_nrm_same = 0;
  size_t worst_nrm_at = 0;
  for (size_t i = 0; i < pos_tbb.size(); ++i) {
    worst_pos = std::max(worst_pos, std::fabs(pos_tbb[i] - pos_cl[i]));
    if (std::fabs(nrm_tbb[i] - nrm_cl[i]) > worst_nrm) worst_nrm_at = i;
    worst_nrm = std::max(worst_nrm, std::fabs(nrm_tbb[i] - nrm_cl[i]));
    worst_pos_same = std::max(worst_pos_same, std::fabs(pos_tbb[i] - pos_cl_same[i]));
    worst_nrm_same = std::max(worst_nrm_same, std::fabs(nrm_tbb[i] - nrm_cl_same[i]));
  }
  EXPECT_LE(worst_pos, kPositionTolMm);
  EXPECT_LE(worst_nrm, kNormalTol)
      << "at vertex " << (worst_nrm_at / 3) % topo.vertex_count << " (patch "
      << (worst_nrm_at / 3) % topo.vertex_count / (topo.grid * topo.grid) << ", row "
      << (worst_nrm_at / 3) % (topo.grid * topo.grid) / topo.grid << ")";
  EXPECT_LE(worst_pos_same, kPositionTolMm);
  EXPECT_LE(worst_nrm_same, kNormalTol);
  RecordProperty("worst_position_mm", std::to_string(worst_pos));
  RecordProperty("worst_normal", std::to_string(worst_nrm));
}

INSTANTIATE_TEST_SUITE_P(ProfilesAndTess, BackendAgreement,
                         ::testing::Combine(::testing::Values("default", "paper", "tubes"),
                                            ::testing::Values(4, 8, 16)),
                         [](const auto& info) {
                           return std::string(std::get<0>(info.param)) + "_T" +
                                  std::to_string(std::get<1>(info.param));
                         });

TEST(OpenClBackend, PerPoseRigsAgreeWithTheCpuPath) {
  // Shaped hands (host/model/shape.h): a rig per pose, read by pose index on the device. Each
  // pose's control points must match the oneTBB path with that pose's rig, and differ from the
  // mean rig's (so the kernel did not read one rig for all).
  SKIP_WITHOUT_OPENCL();
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::Topology topo = hs::buildTopology(8, prof.rig);
  const size_t count = 19;
  std::vector<float> dofs = randomPoses(prof, count, 5u);
  std::vector<HsRig> rigs(count);
  for (size_t i = 0; i < count; ++i) {
    float shape[hs::kShapeDims];
    hs::sampleShape(shape, 11, i, 0);
    rigs[i] = hs::shapedRig(prof, shape);
  }
  std::vector<float> ctrl_tbb(count * hs::kCtrlFloatsPerPose), ctrl_cl(ctrl_tbb.size()),
      ctrl_mean(ctrl_tbb.size());
  std::unique_ptr<hs::Evaluator> tbb = hs::makeTbbEvaluator(hs::borrowTopology(topo));
  tbb->controlNets(ctrl_tbb.data(), nullptr, hs::RigSpan(rigs.data(), 1), dofs.data(), count);
  tbb->controlNets(ctrl_mean.data(), nullptr, prof.rig, dofs.data(), count);
  std::unique_ptr<hs::ClEvaluator> cl =
      hs::makeClEvaluator(hs::defaultClDevice(), hs::borrowTopology(topo));
  cl->controlNets(ctrl_cl.data(), nullptr, prof.rig, dofs.data(), count); // cache the mean rig
  cl->controlNets(ctrl_cl.data(), nullptr, hs::RigSpan(rigs.data(), 1), dofs.data(), count);
  for (size_t p = 0; p < count; ++p) {
    float worst = 0, moved = 0;
    for (size_t k = p * hs::kCtrlFloatsPerPose; k < (p + 1) * hs::kCtrlFloatsPerPose; ++k) {
      worst = std::max(worst, std::fabs(ctrl_tbb[k] - ctrl_cl[k]));
      moved = std::max(moved, std::fabs(ctrl_mean[k] - ctrl_cl[k]));
    }
    EXPECT_LE(worst, kPositionTolMm) << "pose " << p;
    EXPECT_GT(moved, 0.1f) << "pose " << p;
  }
}

TEST(OpenClBackend, NoSuchDeviceIsAnError) {
  SKIP_WITHOUT_OPENCL();
  hs::Topology topo = hs_test::defaultTopology(4);
  try {
    hs::makeClEvaluator(999, hs::borrowTopology(topo));
    FAIL() << "expected an error";
  } catch (const hs::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no device 999"), std::string::npos) << e.what();
  }
}

TEST(OpenClBackend, DevicesAreListed) {
  SKIP_WITHOUT_OPENCL();
  std::vector<hs::ClDeviceInfo> devices = hs::listClDevices();
  ASSERT_FALSE(devices.empty());
  EXPECT_FALSE(devices[0].name.empty());
  EXPECT_GE(devices[0].compute_units, 1u);
}

} // namespace
