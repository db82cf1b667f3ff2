// Sampled cameras (host/render/sampled_cameras.h, `generate --views K`): views depend
// only on (seed, pose, view); they are rigid; every keypoint of every pose lands in the image
// with the margin, in every setup; `--fit` frames the keypoints to the asked fraction; the
// manifest's per-view hand box holds the visible keypoints.
#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"
#include "host/model/layout.h"
#include "host/model/profile.h"
#include "host/model/shape.h"
#include "host/model/topology.h"
#include "host/poses/random_poses.h"
#include "host/render/keypoints.h"
#include "host/render/sampled_cameras.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace {

const hs::HandProfile& prof() {
  static const hs::HandProfile p = hs::loadProfile("default");
  return p;
}

std::vector<float> poses(size_t n) {
  hs::RandomPoseRange range;
  range.max_rotation_deg = 30;
  range.max_translation_mm = 20;
  return hs::randomPoses(prof(), 77, n, range);
}

std::vector<std::array<double, 3>> keypoints(const float* pose, const HsRig& rig = prof().rig) {
  float dofs[hs::kDofFloatsPerPose];
  hs::poseToKernelUnits(dofs, pose);
  HsSkeleton sk;
  hs_skeleton(&rig, dofs, &sk);
  float kp[hs::kJointFloatsPerPose];
  hs::handKeypoints(kp, rig, sk);
  std::vector<std::array<double, 3>> out(HS_NUM_JOINTS);
  for (int j = 0; j < HS_NUM_JOINTS; ++j)
    out[size_t(j)] = {kp[j * 3], kp[j * 3 + 1], kp[j * 3 + 2]};
  return out;
}

TEST(SampledCameras, ViewsDependOnlyOnSeedPoseAndViewAndAreRigid) {
  const std::vector<float> p = poses(20);
  const hs::SampledCameras four({"sphere", 4, 9, 256, 256, 0});
  const hs::SampledCameras two({"sphere", 2, 9, 256, 256, 0});
  const hs::SampledCameras other({"sphere", 2, 10, 256, 256, 0});
  for (size_t i = 0; i < 20; ++i) {
    std::vector<hs::Camera> a, b, c, again;
    four.camerasFor(i, &p[i * hs::kNumDofs], prof().rig, a);
    two.camerasFor(i, &p[i * hs::kNumDofs], prof().rig, b);
    other.camerasFor(i, &p[i * hs::kNumDofs], prof().rig, c);
    four.camerasFor(i, &p[i * hs::kNumDofs], prof().rig, again);
    ASSERT_EQ(a.size(), 4u);
    for (size_t v = 0; v < 2; ++v) {
      EXPECT_EQ(a[v].camera_from_hand, b[v].camera_from_hand);
      EXPECT_EQ(a[v].fx, b[v].fx);
      EXPECT_NE(a[v].camera_from_hand, c[v].camera_from_hand);
    }
    for (size_t v = 0; v < 4; ++v) {
      EXPECT_EQ(a[v].camera_from_hand, again[v].camera_from_hand);
      EXPECT_EQ(a[v].name, "sphere_" + std::to_string(v));
      const auto& m = a[v].camera_from_hand;
      for (int r = 0; r < 3; ++r)
        for (int s = 0; s < 3; ++s) {
          double d = 0;
          for (int k = 0; k < 3; ++k) d += m[size_t(r * 4 + k)] * m[size_t(s * 4 + k)];
          EXPECT_NEAR(d, r == s ? 1.0 : 0.0, 1e-12);
        }
      const double det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
                         m[2] * (m[4] * m[9] - m[5] * m[8]);
      EXPECT_NEAR(det, 1.0, 1e-12);
    }
  }
}

TEST(SampledCameras, EverySetupKeepsTheKeypointsInFrame) {
  const size_t n = 150;
  const std::vector<float> p = poses(n);
  for (const std::string& setup : hs::SampledCameras::setupNames()) {
    const hs::SampledCameras cams({setup, 4, 1, 320, 240, 0});
    double worst = 1e9;
    for (size_t i = 0; i < n; ++i) {
      std::vector<hs::Camera> views;
      cams.camerasFor(i, &p[i * hs::kNumDofs], prof().rig, views);
      for (const hs::Camera& cam : views)
        for (const auto& k : keypoints(&p[i * hs::kNumDofs])) {
          const auto q = cam.toCamera(k.data());
          ASSERT_GT(q[2], 50.0) << setup;
          const auto uv = cam.project(q);
          worst = std::min({worst, uv[0], cam.width - uv[0], uv[1], cam.height - uv[1]});
        }
    }
    std::printf("  %s: keypoints at least %.1f px from the border\n", setup.c_str(), worst);
    EXPECT_GE(worst, 0.08 * 240 - 1e-6) << setup;
  }
  EXPECT_THROW(hs::SampledCameras({"nope", 4, 1, 64, 64, 0}), hs::Error);
  EXPECT_THROW(hs::SampledCameras({"desk", 0, 1, 64, 64, 0}), hs::Error);
}

TEST(SampledCameras, NoCameraLooksAlongTheForearm) {
  // The forearm's axis and the wrist in each pose from its mesh (independent of the camera
  // code, which reads the skeleton's frame): the forearm is rigid, so three of its vertices at
  // rest and posed give the pose's rotation R and the wrist (rest origin) R 0 + t; the axis is
  // R (0, 0, 1). No camera centre lies within kArmConeDeg of it, seen from the wrist.
  const size_t n = 100;
  hs::RandomPoseRange range;
  range.max_rotation_deg = 180;
  range.max_translation_mm = 50;
  const std::vector<float> p = hs::randomPoses(prof(), 78, n, range);
  const hs::Topology topo = hs::buildTopology(2, prof().rig);
  const size_t g = size_t(topo.grid);
  const uint32_t base = uint32_t(size_t(topo.patchOfSlot(HS_FOREARM)) * g * g);
  const uint32_t picks[3] = {base, base + uint32_t(g - 1), base + uint32_t(g * (g - 1))};
  using V = std::array<double, 3>;
  auto sub = [](V a, V b) { return V{a[0] - b[0], a[1] - b[1], a[2] - b[2]}; };
  auto dotv = [](V a, V b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  auto cross = [](V a, V b) {
    return V{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  };
  auto unit = [&](V a) {
    const double l = std::sqrt(dotv(a, a));
    return V{a[0] / l, a[1] / l, a[2] / l};
  };
  // Orthonormal frame (columns e1, e2, e3) of three points.
  auto frame = [&](const V* q) {
    const V e1 = unit(sub(q[1], q[0])), e3 = unit(cross(e1, sub(q[2], q[0])));
    return std::array<V, 3>{e1, cross(e3, e1), e3};
  };
  const hs::PosedBatch rest = hs::posedMesh(prof(), topo, prof().rest.data());
  V r[3];
  for (int k = 0; k < 3; ++k)
    for (int c = 0; c < 3; ++c) r[k][size_t(c)] = rest.positions[size_t(picks[k]) * 3 + size_t(c)];
  const auto fr = frame(r);
  double closest = 180;
  for (const std::string& setup : hs::SampledCameras::setupNames())
    for (const double fit : {0.0, 0.6}) {
      const hs::SampledCameras cams({setup, 4, 3, 256, 256, fit});
      for (size_t i = 0; i < n; ++i) {
        const hs::PosedBatch posed = hs::posedMesh(prof(), topo, &p[i * hs::kNumDofs]);
        V q[3];
        for (int k = 0; k < 3; ++k)
          for (int c = 0; c < 3; ++c)
            q[k][size_t(c)] = posed.positions[size_t(picks[k]) * 3 + size_t(c)];
        const auto fq = frame(q);
        // R = Fq Fr^T; axis = R z; wrist = q0 - R r0.
        V axis{0, 0, 0}, wrist = q[0];
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) {
            double rab = 0;
            for (int k = 0; k < 3; ++k) rab += fq[size_t(k)][size_t(a)] * fr[size_t(k)][size_t(b)];
            if (b == 2) axis[size_t(a)] = rab;
            wrist[size_t(a)] -= rab * r[0][size_t(b)];
          }
        std::vector<hs::Camera> views;
        cams.camerasFor(i, &p[i * hs::kNumDofs], prof().rig, views);
        for (const hs::Camera& cam : views) {
          const auto& m = cam.camera_from_hand; // centre = -R^T t
          V centre{0, 0, 0};
          for (int a = 0; a < 3; ++a)
            for (int k = 0; k < 3; ++k)
              centre[size_t(a)] -= m[size_t(k * 4 + a)] * m[size_t(k * 4 + 3)];
          const V to = sub(centre, wrist);
          const double deg =
              std::acos(std::min(1.0, dotv(to, axis) / std::sqrt(dotv(to, to)))) * 180 / M_PI;
          closest = std::min(closest, deg);
          EXPECT_GE(deg, hs::kArmConeDeg - 1e-6) << setup << " fit " << fit << " pose " << i;
        }
      }
    }
  std::printf("  closest camera to the forearm's axis: %.2f deg\n", closest);
}

TEST(SampledCameras, FitFramesTheKeypointsToTheAskedFraction) {
  const std::vector<float> p = poses(40);
  const hs::SampledCameras cams({"third-person", 3, 2, 200, 160, 0.6});
  for (size_t i = 0; i < 40; ++i) {
    std::vector<hs::Camera> views;
    cams.camerasFor(i, &p[i * hs::kNumDofs], prof().rig, views);
    for (const hs::Camera& cam : views) {
      double u0 = 1e9, u1 = -1e9, v0 = 1e9, v1 = -1e9;
      for (const auto& k : keypoints(&p[i * hs::kNumDofs])) {
        const auto uv = cam.project(cam.toCamera(k.data()));
        u0 = std::min(u0, uv[0]), u1 = std::max(u1, uv[0]), v0 = std::min(v0, uv[1]),
        v1 = std::max(v1, uv[1]);
      }
      EXPECT_NEAR(std::max(u1 - u0, v1 - v0), 0.6 * 160, 1e-6);
      EXPECT_NEAR(0.5 * (u0 + u1), 100.0, 1e-6);
      EXPECT_NEAR(0.5 * (v0 + v1), 80.0, 1e-6);
    }
  }
}

// The keypoints' box of a view, its longer side in pixels.
double boxPixels(const hs::Camera& cam, const std::vector<std::array<double, 3>>& kp) {
  double u0 = 1e9, u1 = -1e9, v0 = 1e9, v1 = -1e9;
  for (const auto& k : kp) {
    const auto uv = cam.project(cam.toCamera(k.data()));
    u0 = std::min(u0, uv[0]), u1 = std::max(u1, uv[0]), v0 = std::min(v0, uv[1]),
    v1 = std::max(v1, uv[1]);
  }
  return std::max(u1 - u0, v1 - v0);
}

TEST(SampledCameras, MinPixelsRedrawsViewsWhereTheHandIsSmall) {
  const std::vector<float> p = poses(60);
  const hs::SampledCameras plain({"third-person", 4, 3, 256, 256, 0});
  hs::CameraSampling o{"third-person", 4, 3, 256, 256, 0};
  o.min_pixels = 64;
  const hs::SampledCameras large(o);
  size_t small = 0;
  double smallest = 1e9;
  for (size_t i = 0; i < 60; ++i) {
    const auto kp = keypoints(&p[i * hs::kNumDofs]);
    std::vector<hs::Camera> a, b;
    plain.camerasFor(i, &p[i * hs::kNumDofs], prof().rig, a);
    large.camerasFor(i, &p[i * hs::kNumDofs], prof().rig, b);
    for (const hs::Camera& cam : a) small += boxPixels(cam, kp) < 64;
    for (const hs::Camera& cam : b) smallest = std::min(smallest, boxPixels(cam, kp));
  }
  std::printf("  third-person 256 px: %zu of 240 views under 64 px; with --min-pixels 64 the "
              "smallest is %.1f px\n",
              small, smallest);
  EXPECT_GT(small, 20u); // the setup does make small views
  EXPECT_GE(smallest, 64.0);
  o.fit = 0.2; // fitted views span 0.2 x 256 = 51.2 px: fewer than asked
  EXPECT_THROW(hs::SampledCameras{o}, hs::Error);
}

TEST(SampledCameras, FitFramesAShapedHandsOwnKeypoints) {
  // A larger hand (host/model/shape.h) is framed by its own keypoints, not the mean hand's.
  std::array<float, hs::kShapeDims> shape = hs::meanShape();
  shape[hs::kShapeScale] = 1.15f;
  const HsRig rig = hs::shapedRig(prof(), shape.data());
  const std::vector<float> p = poses(10);
  const hs::SampledCameras cams({"sphere", 2, 4, 200, 200, 0.5});
  for (size_t i = 0; i < 10; ++i) {
    std::vector<hs::Camera> views;
    cams.camerasFor(i, &p[i * hs::kNumDofs], rig, views);
    for (const hs::Camera& cam : views)
      EXPECT_NEAR(boxPixels(cam, keypoints(&p[i * hs::kNumDofs], rig)), 100.0, 1e-6);
  }
}

TEST(SampledCameras, ManifestBoxHoldsTheVisibleKeypoints) {
  hs_test::TempDir dir;
  const hs_test::CliRun r = hs_test::runCli(
      "generate --poses " + hs_test::dataFile("gestures.csv") +
      " --views 3 --camera-setup desk --fit 0.7 --size 128x128 --mesh none --quiet --out " +
      dir.file("out"));
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream in(hs_test::readBytes(dir.file("out/manifest.jsonl")));
  size_t views = 0;
  for (std::string line; std::getline(in, line);) {
    const nlohmann::json rec = nlohmann::json::parse(line);
    ASSERT_EQ(rec["views"].size(), 3u);
    for (const auto& v : rec["views"]) {
      ASSERT_TRUE(v["bbox"].is_array()) << v["camera"]["name"];
      const double x0 = v["bbox"][0], y0 = v["bbox"][1], x1 = v["bbox"][2], y1 = v["bbox"][3];
      EXPECT_GE(std::max(x1 - x0, y1 - y0), 0.7 * 128 - 2); // the skin is beyond the keypoints
      for (int j = 0; j < HS_NUM_JOINTS; ++j) {
        if (!v["visible"][size_t(j)].get<bool>()) continue;
        const double u = v["keypoints_2d"][size_t(j)][0], w = v["keypoints_2d"][size_t(j)][1];
        EXPECT_GE(u, x0 - 1);
        EXPECT_LE(u, x1 + 1);
        EXPECT_GE(w, y0 - 1);
        EXPECT_LE(w, y1 + 1);
      }
      ++views;
    }
  }
  EXPECT_EQ(views, 13u * 3u);
  // --views and --camera are two ways to give cameras: not both.
  const hs_test::CliRun both =
      hs_test::runCli("generate --poses " + hs_test::dataFile("gestures.csv") +
                      " --views 2 --camera back --out " + dir.file("b"));
  EXPECT_EQ(both.status, 1) << both.output;
}

} // namespace
