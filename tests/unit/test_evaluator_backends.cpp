// The evaluator siblings and their factory: serial and oneTBB give the same bits, the factory
// picks and names the back end (and falls back with a notice), and evaluatePoses / PosedBatch
// are the per-pose chain batched. The random poses they use: unit/test_random_poses.cpp.
#include "host/eval/cl_evaluator.h"
#include "host/eval/cl_fork.h"
#include "host/eval/evaluator_factory.h"
#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"
#include "host/model/layout.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/random_poses.h"
#include "host/util/error.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace {

using hs_test::errorOf;
using hs_test::firstBitDifference;
using hs_test::requireOpenCl;

bool startsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// Random poses in kernel units (translation within +-100 mm).
std::vector<float> kernelPoses(const hs::HandProfile& prof, uint64_t seed, size_t count) {
  hs::RandomPoseRange range;
  range.max_translation_mm = 100;
  const std::vector<float> file_units = hs::randomPoses(prof, seed, count, range);
  std::vector<float> out(count * hs::kDofFloatsPerPose);
  for (size_t p = 0; p < count; ++p)
    hs::poseToKernelUnits(&out[p * hs::kDofFloatsPerPose], &file_units[p * hs::kNumDofs]);
  return out;
}

struct Evaluated {
  std::vector<float> ctrl, joints, positions, normals;
};

Evaluated evaluate(hs::Evaluator& ev, const hs::HandProfile& prof, const std::vector<float>& dofs,
                   size_t count) {
  const hs::Topology& topo = ev.topology();
  Evaluated e;
  e.ctrl.assign(count * hs::kCtrlFloatsPerPose, -1.0f);
  e.joints.assign(count * hs::kJointFloatsPerPose, -1.0f);
  e.positions.assign(count * topo.vertex_count * 3, -1.0f);
  e.normals.assign(e.positions.size(), -1.0f);
  ev.controlNets(e.ctrl.data(), e.joints.data(), prof.rig, dofs.data(), count);
  ev.surfaces(e.positions.data(), e.normals.data(), e.ctrl.data(), count);
  return e;
}

// ---- (a) serial == oneTBB, bit for bit ----------------------------------------------------

TEST(Evaluators, SerialAndTbbAreBitIdentical) {
  const size_t count = 50;
  for (const char* profile_name : {"default", "paper", "tubes"}) {
    const hs::HandProfile prof = hs::loadProfile(profile_name);
    const std::vector<float> dofs = kernelPoses(prof, 2024, count);
    for (int tess : {4, 9}) {
      SCOPED_TRACE(std::string(profile_name) + " T=" + std::to_string(tess));
      const hs::Topology topo = hs::buildTopology(tess, prof.rig);
      std::unique_ptr<hs::Evaluator> serial = hs::makeSerialEvaluator(hs::borrowTopology(topo));
      std::unique_ptr<hs::Evaluator> tbb = hs::makeTbbEvaluator(hs::borrowTopology(topo));
      EXPECT_EQ(serial->name(), "serial");
      EXPECT_EQ(tbb->name(), "tbb");
      EXPECT_EQ(tbb->topology().vertex_count, topo.vertex_count);
      const Evaluated s = evaluate(*serial, prof, dofs, count);
      const Evaluated t = evaluate(*tbb, prof, dofs, count);
      EXPECT_EQ(firstBitDifference(s.ctrl, t.ctrl), -1) << "ctrl";
      EXPECT_EQ(firstBitDifference(s.joints, t.joints), -1) << "joints";
      EXPECT_EQ(firstBitDifference(s.positions, t.positions), -1) << "positions";
      EXPECT_EQ(firstBitDifference(s.normals, t.normals), -1) << "normals";
      // Every output was written (the -1 fill would survive in a skipped range of normals,
      // which are unit vectors) and is finite.
      for (size_t v = 0; v < s.normals.size() / 3; ++v) {
        const double n = std::sqrt(double(s.normals[v * 3]) * s.normals[v * 3] +
                                   double(s.normals[v * 3 + 1]) * s.normals[v * 3 + 1] +
                                   double(s.normals[v * 3 + 2]) * s.normals[v * 3 + 2]);
        ASSERT_NEAR(n, 1.0, 1e-3) << "normal " << v;
      }
      for (float x : s.positions) ASSERT_TRUE(std::isfinite(x));
      // The poses differ, so the meshes do (a loop stuck on pose 0 would give equal copies).
      EXPECT_NE(firstBitDifference(s.positions.data(), s.positions.data() + topo.vertex_count * 3,
                                   topo.vertex_count * 3),
                -1);
      // joints may be null: the control nets stay the same.
      std::vector<float> ctrl_no_joints(s.ctrl.size());
      tbb->controlNets(ctrl_no_joints.data(), nullptr, prof.rig, dofs.data(), count);
      EXPECT_EQ(firstBitDifference(ctrl_no_joints, s.ctrl), -1);
    }
  }
}

// ---- (b), (c), (d) the factory -------------------------------------------------------------

TEST(EvaluatorFactory, SerialAndTbbAreNamedWithoutNotice) {
  const hs::Topology topo = hs_test::defaultTopology(4);
  hs::EvaluatorChoice serial = hs::makeEvaluator(hs::Backend::kSerial, hs::borrowTopology(topo));
  ASSERT_TRUE(serial.evaluator);
  EXPECT_EQ(serial.evaluator->name(), "serial");
  EXPECT_EQ(serial.notice, "");
  EXPECT_EQ(serial.evaluator->topology().tess, 4);
  hs::EvaluatorChoice tbb = hs::makeEvaluator(hs::Backend::kTbb, hs::borrowTopology(topo));
  ASSERT_TRUE(tbb.evaluator);
  EXPECT_EQ(tbb.evaluator->name(), "tbb");
  EXPECT_EQ(tbb.notice, "");
  // kTbb / kSerial never touch OpenCL: a bad device index does not matter.
  EXPECT_EQ(hs::makeEvaluator(hs::Backend::kTbb, hs::borrowTopology(topo), 999).evaluator->name(),
            "tbb");
  EXPECT_EQ(
      hs::makeEvaluator(hs::Backend::kSerial, hs::borrowTopology(topo), 999).evaluator->name(),
      "serial");
}

TEST(EvaluatorFactory, AutoPicksOpenClOrFallsBackToTbbWithNotice) {
  const hs::HandProfile& prof = hs_test::defaultProfile();
  const hs::Topology topo = hs::buildTopology(4, prof.rig);
  hs::EvaluatorChoice choice = hs::makeEvaluator(hs::Backend::kAuto, hs::borrowTopology(topo));
  ASSERT_TRUE(choice.evaluator);
  const std::string name = choice.evaluator->name();
  EXPECT_EQ(choice.notice.find('\n'), std::string::npos) << choice.notice;
  const size_t count = 5;
  const std::vector<float> dofs = kernelPoses(prof, 77, count);
  std::unique_ptr<hs::Evaluator> serial = hs::makeSerialEvaluator(hs::borrowTopology(topo));
  const Evaluated want = evaluate(*serial, prof, dofs, count);
  const Evaluated got = evaluate(*choice.evaluator, prof, dofs, count);
  if (startsWith(name, "opencl (")) {
    EXPECT_TRUE(hs::openClBuiltIn());
    ASSERT_EQ(name.back(), ')') << name;
    const std::string device = name.substr(8, name.size() - 9);
    EXPECT_FALSE(device.empty());
    EXPECT_EQ(choice.notice, "back end: OpenCL on " + device);
    // The OpenCL evaluator agrees with serial within the documented 1e-3 mm.
    float worst = 0;
    for (size_t i = 0; i < want.positions.size(); ++i)
      worst = std::max(worst, std::fabs(want.positions[i] - got.positions[i]));
    EXPECT_LE(worst, 1e-3f);
  } else {
    EXPECT_EQ(name, "tbb");
    EXPECT_TRUE(startsWith(choice.notice, "back end: oneTBB (OpenCL unavailable: "))
        << choice.notice;
    EXPECT_EQ(choice.notice.back(), ')') << choice.notice;
    EXPECT_FALSE(requireOpenCl()) << "HANDSYNTH_REQUIRE_OPENCL=1 but auto fell back: "
                                  << choice.notice;
    EXPECT_EQ(firstBitDifference(want.positions, got.positions), -1);
  }
  if (!hs::openClBuiltIn()) {
    EXPECT_EQ(name, "tbb");
  }
}

TEST(EvaluatorFactory, OpenClWithBadDeviceThrowsAndAutoFallsBack) {
  SKIP_WITHOUT_OPENCL();
  const hs::Topology topo = hs_test::defaultTopology(4);
  const std::string msg =
      errorOf([&] { hs::makeEvaluator(hs::Backend::kOpenCl, hs::borrowTopology(topo), 999); });
  EXPECT_NE(msg.find("no device 999"), std::string::npos) << msg;
  EXPECT_NE(msg.find("OpenCL"), std::string::npos) << msg;

  hs::EvaluatorChoice fallback =
      hs::makeEvaluator(hs::Backend::kAuto, hs::borrowTopology(topo), 999);
  ASSERT_TRUE(fallback.evaluator);
  EXPECT_EQ(fallback.evaluator->name(), "tbb");
  EXPECT_TRUE(startsWith(fallback.notice, "back end: oneTBB (OpenCL unavailable: "))
      << fallback.notice;
  EXPECT_NE(fallback.notice.find("no device 999"), std::string::npos) << fallback.notice;
  EXPECT_EQ(fallback.notice.find('\n'), std::string::npos) << fallback.notice;

  // Device 0 exists: kOpenCl gives the OpenCL evaluator, without a notice.
  hs::EvaluatorChoice cl = hs::makeEvaluator(hs::Backend::kOpenCl, hs::borrowTopology(topo), 0);
  ASSERT_TRUE(cl.evaluator);
  EXPECT_TRUE(startsWith(cl.evaluator->name(), "opencl (")) << cl.evaluator->name();
  EXPECT_EQ(cl.notice, "");
}

// A child forked after its parent started OpenCL never calls PoCL (whose runtime does not
// survive fork: its first enqueue or release would wait forever): auto takes oneTBB, opencl is
// an error naming the fix, the inherited evaluator throws, and destroying it returns (its
// handles are leaked). The child reports through its exit status; the parent waits at most
// waitLimit for it (a hang is a failure, not a stuck test).
TEST(EvaluatorFactory, ForkedChildOfAnOpenClProcessNeverCallsOpenCl) {
  SKIP_WITHOUT_OPENCL();
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::Topology topo = hs::buildTopology(4, prof.rig);
  const std::vector<float> dofs = kernelPoses(prof, 7, 3);
  hs::EvaluatorChoice cl = hs::makeEvaluator(hs::Backend::kOpenCl, hs::borrowTopology(topo), 0);
  ASSERT_TRUE(cl.opencl);
  const Evaluated before = evaluate(*cl.evaluator, prof, dofs, 3); // PoCL's threads run
  ASSERT_FALSE(hs::openClInheritedThroughFork());

  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    int failures = 0;
    auto expect = [&](bool ok, int bit) { failures |= ok ? 0 : bit; };
    expect(hs::openClInheritedThroughFork(), 1);
    hs::EvaluatorChoice fallback =
        hs::makeEvaluator(hs::Backend::kAuto, hs::borrowTopology(topo), 0);
    expect(fallback.evaluator->name() == "tbb" && !fallback.opencl, 2);
    expect(fallback.notice.find("forked") != std::string::npos, 4);
    std::string explicit_error;
    try {
      hs::makeEvaluator(hs::Backend::kOpenCl, hs::borrowTopology(topo), 0);
    } catch (const hs::Error& e) {
      explicit_error = e.what();
    }
    expect(explicit_error.find("backend \"tbb\"") != std::string::npos &&
               explicit_error.find("spawn or forkserver") != std::string::npos,
           8);
    bool inherited_threw = false;
    try {
      evaluate(*cl.evaluator, prof, dofs, 3);
    } catch (const hs::Error&) {
      inherited_threw = true;
    }
    expect(inherited_threw, 16);
    expect(hs::listClDevices().empty(), 32);
    const Evaluated tbb = evaluate(*fallback.evaluator, prof, dofs, 3);
    float worst = 0;
    for (size_t i = 0; i < tbb.positions.size(); ++i)
      worst = std::max(worst, std::fabs(tbb.positions[i] - before.positions[i]));
    expect(worst <= 1e-3f, 64); // README: the back ends agree within 1e-3 mm
    cl.evaluator.reset();       // leaks its handles instead of waiting on PoCL
    ::_exit(failures);
  }
  const auto deadline = std::chrono::steady_clock::now() + hs_test::waitLimit(120);
  int raw = 0;
  pid_t done = 0;
  while ((done = ::waitpid(pid, &raw, WNOHANG)) == 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (done == 0) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &raw, 0);
    FAIL() << "the forked child hung (in PoCL?)";
  }
  ASSERT_TRUE(WIFEXITED(raw)) << "child killed by signal " << WTERMSIG(raw);
  EXPECT_EQ(WEXITSTATUS(raw), 0) << "failed checks (bits): " << WEXITSTATUS(raw);
  // The parent keeps its OpenCL.
  EXPECT_FALSE(hs::openClInheritedThroughFork());
  const Evaluated again = evaluate(*cl.evaluator, prof, dofs, 3);
  EXPECT_EQ(firstBitDifference(again.positions, before.positions), -1);
}

// ---- (e) parseBackend ------------------------------------------------------------------------

TEST(EvaluatorFactory, ParseBackend) {
  EXPECT_EQ(hs::parseBackend("auto"), hs::Backend::kAuto);
  EXPECT_EQ(hs::parseBackend("opencl"), hs::Backend::kOpenCl);
  EXPECT_EQ(hs::parseBackend("tbb"), hs::Backend::kTbb);
  EXPECT_EQ(hs::parseBackend("serial"), hs::Backend::kSerial);
  for (const char* bad : {"gpu", "OpenCL", "", "tbb ", "cuda"}) {
    const std::string msg = errorOf([&] { hs::parseBackend(bad); });
    EXPECT_NE(msg.find("'" + std::string(bad) + "'"), std::string::npos) << msg;
  }
}

// ---- (f) evaluatePoses / PosedBatch -----------------------------------------------------------

TEST(PosedBatch, EvaluatePosesEqualsPosedMeshPerPose) {
  const hs::HandProfile& prof = hs_test::defaultProfile();
  const hs::Topology topo = hs::buildTopology(5, prof.rig);
  const size_t V = topo.vertex_count;
  hs::RandomPoseRange range;
  range.max_translation_mm = 80;
  const std::vector<float> poses = hs::randomPoses(prof, 99, 3, range);

  for (const bool use_tbb : {false, true}) {
    SCOPED_TRACE(use_tbb ? "tbb" : "serial");
    std::unique_ptr<hs::Evaluator> ev = use_tbb ? hs::makeTbbEvaluator(hs::borrowTopology(topo))
                                                : hs::makeSerialEvaluator(hs::borrowTopology(topo));
    hs::PosedBatch batch;
    hs::evaluatePoses(batch, *ev, prof.rig, poses.data(), 3);
    ASSERT_EQ(batch.count, 3u);
    ASSERT_EQ(batch.dofs.size(), 3 * hs::kDofFloatsPerPose);
    ASSERT_EQ(batch.ctrl.size(), 3 * hs::kCtrlFloatsPerPose);
    ASSERT_EQ(batch.joints.size(), 3 * hs::kJointFloatsPerPose);
    ASSERT_EQ(batch.positions.size(), 3 * V * 3);
    ASSERT_EQ(batch.normals.size(), 3 * V * 3);
    for (size_t i = 0; i < 3; ++i) {
      SCOPED_TRACE("pose " + std::to_string(i));
      const hs::PosedBatch one = hs::posedMesh(prof, topo, &poses[i * hs::kNumDofs]);
      ASSERT_EQ(one.count, 1u);
      // Kernel units: degrees -> radians, mm unchanged.
      for (int d = 0; d < hs::kNumDofs; ++d) {
        const double file = poses[i * hs::kNumDofs + size_t(d)];
        const bool deg = hs::dofTable()[size_t(d)].unit == hs::DofUnit::kDegrees;
        EXPECT_NEAR(batch.dofsOf(i)[d], deg ? file * M_PI / 180.0 : file, 1e-6) << d;
      }
      EXPECT_EQ(firstBitDifference(batch.dofsOf(i), one.dofs.data(), hs::kDofFloatsPerPose), -1);
      EXPECT_EQ(firstBitDifference(batch.ctrlOf(i), one.ctrl.data(), hs::kCtrlFloatsPerPose), -1);
      EXPECT_EQ(firstBitDifference(batch.jointsOf(i), one.joints.data(), hs::kJointFloatsPerPose),
                -1);
      EXPECT_EQ(firstBitDifference(batch.positionsOf(i, topo), one.positions.data(), V * 3), -1);
      EXPECT_EQ(firstBitDifference(batch.normalsOf(i, topo), one.normals.data(), V * 3), -1);
      // The accessors point into the flat arrays at pose i's offset.
      EXPECT_EQ(batch.jointsOf(i), &batch.joints[i * 63]);
      EXPECT_EQ(batch.positionsOf(i, topo), &batch.positions[i * V * 3]);
      const hs::MeshView mesh = batch.mesh(i, topo);
      EXPECT_EQ(mesh.positions, batch.positionsOf(i, topo));
      EXPECT_EQ(mesh.normals, batch.normalsOf(i, topo));
      EXPECT_EQ(firstBitDifference(mesh.positions, one.positions.data(), V * 3), -1);
      EXPECT_EQ(mesh.part_ids, topo.part_ids.data());
      EXPECT_EQ(mesh.vertex_count, V);
      EXPECT_EQ(mesh.indices, topo.indices.data());
      EXPECT_EQ(mesh.triangle_count, topo.triangle_count);
    }
    // Distinct poses, distinct meshes.
    EXPECT_NE(firstBitDifference(batch.positionsOf(0, topo), batch.positionsOf(1, topo), V * 3),
              -1);

    // Reused for fewer poses: resized, the same values for the poses kept.
    const std::vector<float> first_mesh(batch.positionsOf(1, topo),
                                        batch.positionsOf(1, topo) + V * 3);
    hs::evaluatePoses(batch, *ev, prof.rig, poses.data() + hs::kNumDofs, 2);
    EXPECT_EQ(batch.count, 2u);
    EXPECT_EQ(batch.positions.size(), 2 * V * 3);
    EXPECT_EQ(batch.joints.size(), 2 * hs::kJointFloatsPerPose);
    EXPECT_EQ(firstBitDifference(batch.positionsOf(0, topo), first_mesh.data(), V * 3), -1);
  }
}

} // namespace
