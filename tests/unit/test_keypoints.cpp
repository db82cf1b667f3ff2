// hs::projectKeypoints against closed form: a camera 500 mm behind the hand along its z axis,
// identity rotation, fx = fy = 100, principal point (32, 24), 64 x 48 pixels. A hand point p
// is at p + (0, 0, 500) in camera space and projects to (100 x / z + 32, 100 y / z + 24).
#include "host/eval/posed_mesh.h"
#include "host/poses/random_poses.h"
#include "host/render/camera.h"
#include "host/render/keypoints.h"
#include "kernels/hand_model.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <tuple>
#include <vector>

namespace {

constexpr int kW = 64, kH = 48;
constexpr double kInf = std::numeric_limits<double>::infinity();

hs::Camera testCamera() {
  hs::Camera cam;
  cam.name = "test";
  cam.fx = cam.fy = 100;
  cam.cx = 32;
  cam.cy = 24;
  cam.width = kW;
  cam.height = kH;
  cam.camera_from_hand = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 500, 0, 0, 0, 1};
  return cam;
}

// 21 joints: a spread of points near z = 0 (camera depth 495..505), inside the image, plus a
// few placed on purpose: on the image border, outside it, and behind the camera.
struct Joints {
  std::vector<float> xyz; // 21 x 3, hand space
  std::array<bool, HS_NUM_JOINTS> inside{};
  std::array<bool, HS_NUM_JOINTS> front{};
};

// Indices of the special joints.
constexpr int kAtOrigin = 0;      // (0, 0, 0) -> pixel (32, 24)
constexpr int kLeftTopEdge = 1;   // (-160, -120, 0) -> pixel (0, 0): inside
constexpr int kRightEdge = 2;     // (160, 0, 0) -> u = 64: outside (u < width fails)
constexpr int kBottomEdge = 3;    // (0, 120, 0) -> v = 48: outside
constexpr int kFarOutside = 4;    // (1000, 0, 0) -> u = 232
constexpr int kLeftOutside = 5;   // (-161, 0, 0) -> u < 0
constexpr int kBehind = 6;        // z = -600 -> z_cam = -100
constexpr int kOnCameraPlane = 7; // z = -500 -> z_cam = 0: not in front
constexpr int kFractional = 8;    // pixel (10.7, 5.2)

Joints testJoints() {
  Joints j;
  j.xyz.resize(HS_NUM_JOINTS * 3);
  auto set = [&](int k, double x, double y, double z, bool inside, bool front) {
    j.xyz[size_t(k) * 3] = float(x);
    j.xyz[size_t(k) * 3 + 1] = float(y);
    j.xyz[size_t(k) * 3 + 2] = float(z);
    j.inside[size_t(k)] = inside;
    j.front[size_t(k)] = front;
  };
  set(kAtOrigin, 0, 0, 0, true, true);
  set(kLeftTopEdge, -160, -120, 0, true, true);
  set(kRightEdge, 160, 0, 0, false, true);
  set(kBottomEdge, 0, 120, 0, false, true);
  set(kFarOutside, 1000, 0, 0, false, true);
  set(kLeftOutside, -161, 0, 0, false, true);
  set(kBehind, 10, 20, -600, false, false);
  set(kOnCameraPlane, 10, 20, -500, false, false);
  // u = 100 x / 500 + 32 = 10.7 -> x = -106.5; v = 100 y / 500 + 24 = 5.2 -> y = -94.
  set(kFractional, -106.5, -94, 0, true, true);
  // The rest: a grid inside the image, depths 495..505 mm.
  for (int k = 9; k < HS_NUM_JOINTS; ++k) {
    const int i = k - 9; // 0..11
    set(k, -120 + 20.25 * (i % 4) * 3, -80 + 55.5 * (i / 4), -5 + (i % 5) * 2.5, true, true);
  }
  return j;
}

std::array<double, 3> cameraOf(const Joints& j, int k) {
  return {double(j.xyz[size_t(k) * 3]), double(j.xyz[size_t(k) * 3 + 1]),
          double(j.xyz[size_t(k) * 3 + 2]) + 500.0};
}

std::vector<float> constantDepth(float z) {
  return std::vector<float>(size_t(kW) * kH, z);
}

TEST(Keypoints, CameraAndPixelCoordinatesAreClosedForm) {
  const hs::Camera cam = testCamera();
  const Joints j = testJoints();
  // The test's grid really is inside the image, the special joints where they should be.
  for (int k = 9; k < HS_NUM_JOINTS; ++k) {
    const auto c = cameraOf(j, k);
    const double u = 100 * c[0] / c[2] + 32, v = 100 * c[1] / c[2] + 24;
    ASSERT_TRUE(u >= 0 && u < kW && v >= 0 && v < kH) << k << ": " << u << ", " << v;
    ASSERT_TRUE(c[2] >= 495 && c[2] <= 505) << k;
  }
  const hs::ViewKeypoints kp = hs::projectKeypoints(cam, j.xyz.data(), nullptr);
  for (int k = 0; k < HS_NUM_JOINTS; ++k) {
    SCOPED_TRACE("joint " + std::to_string(k));
    const auto c = cameraOf(j, k);
    for (int r = 0; r < 3; ++r) EXPECT_DOUBLE_EQ(kp.camera[size_t(k)][size_t(r)], c[size_t(r)]);
    EXPECT_EQ(kp.in_front[size_t(k)], j.front[size_t(k)]);
    if (j.front[size_t(k)]) {
      EXPECT_NEAR(kp.pixel[size_t(k)][0], 100 * c[0] / c[2] + 32, 1e-12);
      EXPECT_NEAR(kp.pixel[size_t(k)][1], 100 * c[1] / c[2] + 24, 1e-12);
      // Camera::project is the same formula.
      const std::array<double, 2> px = cam.project(c);
      EXPECT_EQ(px[0], kp.pixel[size_t(k)][0]);
      EXPECT_EQ(px[1], kp.pixel[size_t(k)][1]);
    } else {
      EXPECT_TRUE(std::isnan(kp.pixel[size_t(k)][0]));
      EXPECT_TRUE(std::isnan(kp.pixel[size_t(k)][1]));
    }
    // No depth map: nothing is visible.
    EXPECT_FALSE(kp.visible[size_t(k)]);
  }
  // Exact values at the special joints.
  EXPECT_EQ(kp.pixel[kAtOrigin][0], 32.0);
  EXPECT_EQ(kp.pixel[kAtOrigin][1], 24.0);
  EXPECT_EQ(kp.pixel[kLeftTopEdge][0], 0.0);
  EXPECT_EQ(kp.pixel[kLeftTopEdge][1], 0.0);
  EXPECT_EQ(kp.pixel[kRightEdge][0], 64.0);
  EXPECT_EQ(kp.pixel[kBottomEdge][1], 48.0);
  EXPECT_NEAR(kp.pixel[kFractional][0], 10.7, 1e-12);
  EXPECT_NEAR(kp.pixel[kFractional][1], 5.2, 1e-12);
  EXPECT_EQ(kp.camera[kBehind][2], -100.0);
  EXPECT_EQ(kp.camera[kOnCameraPlane][2], 0.0);

  // toCamera with a rotation too: 90 degrees about z (x -> y), then +500 along z.
  hs::Camera rotated = cam;
  rotated.camera_from_hand = {0, -1, 0, 7, 1, 0, 0, -3, 0, 0, 1, 500, 0, 0, 0, 1};
  const double p[3] = {10, 20, 30};
  const std::array<double, 3> c = rotated.toCamera(p);
  EXPECT_EQ(c[0], -20.0 + 7);
  EXPECT_EQ(c[1], 10.0 - 3);
  EXPECT_EQ(c[2], 530.0);
}

TEST(Keypoints, VisibilityAgainstDepthMaps) {
  const hs::Camera cam = testCamera();
  const Joints j = testJoints();

  // Background everywhere: every keypoint in front and inside the image is visible.
  const std::vector<float> background = constantDepth(float(kInf));
  hs::ViewKeypoints kp = hs::projectKeypoints(cam, j.xyz.data(), background.data());
  int visible = 0;
  for (int k = 0; k < HS_NUM_JOINTS; ++k) {
    EXPECT_EQ(kp.visible[size_t(k)], j.inside[size_t(k)] && j.front[size_t(k)]) << k;
    visible += kp.visible[size_t(k)];
  }
  EXPECT_EQ(visible, 15); // origin, top-left corner, fractional and the 12 grid points

  // A plane at 400 mm: more than 15 mm in front of every joint (z_cam 495..505): all hidden.
  const std::vector<float> near_plane = constantDepth(400.0f);
  kp = hs::projectKeypoints(cam, j.xyz.data(), near_plane.data());
  for (int k = 0; k < HS_NUM_JOINTS; ++k) EXPECT_FALSE(kp.visible[size_t(k)]) << k;

  // A plane at 490 mm: within the 15 mm margin of every joint (z_cam - 15 <= 490): visible.
  const std::vector<float> skin = constantDepth(490.0f);
  kp = hs::projectKeypoints(cam, j.xyz.data(), skin.data());
  for (int k = 0; k < HS_NUM_JOINTS; ++k)
    EXPECT_EQ(kp.visible[size_t(k)], j.inside[size_t(k)] && j.front[size_t(k)]) << k;

  // The margin is inclusive: the origin joint has z_cam = 500, so a surface at exactly 485 is
  // within it and one at 484.5 is not.
  EXPECT_EQ(hs::kKeypointVisibilityMarginMm, 15.0);
  kp = hs::projectKeypoints(cam, j.xyz.data(), constantDepth(485.0f).data());
  EXPECT_TRUE(kp.visible[kAtOrigin]);
  kp = hs::projectKeypoints(cam, j.xyz.data(), constantDepth(484.5f).data());
  EXPECT_FALSE(kp.visible[kAtOrigin]);
  // Depth behind the joint (the joint's own back side) never hides it.
  kp = hs::projectKeypoints(cam, j.xyz.data(), constantDepth(900.0f).data());
  EXPECT_TRUE(kp.visible[kAtOrigin]);

  // The depth is read at pixel (floor u, floor v): the fractional joint at (10.7, 5.2) reads
  // pixel (10, 5); an occluder at (11, 5) or (10, 6) does not hide it, one at (10, 5) does.
  for (const auto& [px, py, hidden] : std::vector<std::tuple<int, int, bool>>{
           {10, 5, true}, {11, 5, false}, {10, 6, false}, {9, 5, false}, {10, 4, false}}) {
    std::vector<float> depth = constantDepth(float(kInf));
    depth[size_t(py) * kW + size_t(px)] = 300.0f;
    kp = hs::projectKeypoints(cam, j.xyz.data(), depth.data());
    EXPECT_EQ(kp.visible[kFractional], !hidden) << px << ", " << py;
    EXPECT_TRUE(kp.visible[kAtOrigin]); // its pixel (32, 24) is untouched
  }
  // The joint at pixel (0, 0) reads the first pixel; the last pixel of the map is pixel
  // (63, 47), reached by no joint here: an occluder there changes nothing.
  {
    std::vector<float> depth = constantDepth(float(kInf));
    depth[0] = 300.0f;
    depth.back() = 300.0f;
    kp = hs::projectKeypoints(cam, j.xyz.data(), depth.data());
    EXPECT_FALSE(kp.visible[kLeftTopEdge]);
    int n = 0;
    for (int k = 0; k < HS_NUM_JOINTS; ++k) n += kp.visible[size_t(k)];
    EXPECT_EQ(n, 14);
  }
}

// Fingertip keypoints lie on the skin: each is a vertex of the mesh (the tip cap's apex, to
// float rounding), at the tip_cap length beyond the tip joint along the distal bone; every
// other keypoint is its joint centre, bit for bit. Both profiles, random poses.
TEST(Keypoints, FingertipsOnTheSkinJointsAtTheirCentres) {
  for (const char* name : {"default", "paper"}) {
    const hs::HandProfile prof = hs::loadProfile(name);
    const hs::Topology topo = hs::buildTopology(6, prof.rig);
    hs::RandomPoseRange range;
    range.max_translation_mm = 30;
    for (int trial = 0; trial < 10; ++trial) {
      std::vector<float> pose(HS_NUM_DOFS);
      hs::randomPoses(pose.data(), prof, 404, size_t(trial), 1, range);
      const hs::PosedBatch hand = hs::posedMesh(prof, topo, pose.data());
      float keypoints[3 * HS_NUM_JOINTS];
      HsSkeleton sk;
      hs_skeleton(&prof.rig, hand.dofsOf(0), &sk);
      hs::handKeypoints(keypoints, prof.rig, sk);
      for (int j = 0; j < HS_NUM_JOINTS; ++j) {
        const bool tip = j % 4 == 0 && j > 0;
        const float* k = keypoints + j * 3;
        const float* joint = hand.jointsOf(0) + j * 3;
        if (!tip) {
          for (int r = 0; r < 3; ++r) EXPECT_EQ(k[r], joint[r]) << name << " keypoint " << j;
          continue;
        }
        const int c = j / 4 - 1;
        double nearest = 1e30, from_joint = 0;
        for (size_t v = 0; v < topo.vertex_count; ++v) {
          double d2 = 0;
          for (int r = 0; r < 3; ++r) d2 += std::pow(double(hand.positions[v * 3 + r]) - k[r], 2);
          nearest = std::min(nearest, std::sqrt(d2));
        }
        for (int r = 0; r < 3; ++r) from_joint += std::pow(double(k[r]) - joint[r], 2);
        EXPECT_LT(nearest, 1e-3) << name << " trial " << trial << " tip " << j;
        EXPECT_NEAR(std::sqrt(from_joint), prof.rig.tip_cap[c], 1e-3) << name << " tip " << j;
      }
    }
  }
}

// A camera whose centre is `centre` (hand space) with rows x_cam, y_cam, z_cam of its rotation.
hs::Camera cameraAt(const double centre[3], const double rows[3][3]) {
  hs::Camera cam;
  cam.name = "probe";
  cam.fx = cam.fy = 100;
  cam.cx = 32;
  cam.cy = 24;
  cam.width = 64;
  cam.height = 48;
  for (int r = 0; r < 3; ++r) {
    double t = 0;
    for (int k = 0; k < 3; ++k) {
      cam.camera_from_hand[size_t(r * 4 + k)] = rows[r][k];
      t -= rows[r][k] * centre[k];
    }
    cam.camera_from_hand[size_t(r * 4 + 3)] = t;
  }
  cam.camera_from_hand[15] = 1;
  return cam;
}

// Visibility margins from the model, in closed form on the paper profile at pose 0 (every
// finger straight along -z, dorsal n = +y, e = +x, half-sizes L/3): a camera straight above the
// index PIP sees its skin t (the two phalanges' mean half-height) above it, one from the side w,
// one looking back along the finger the middle phalanx's length; the fingertip is on the skin.
TEST(Keypoints, MarginsFromTheModelInClosedForm) {
  const hs::HandProfile prof = hs::loadProfile("paper");
  const hs::Topology topo = hs::buildTopology(4, prof.rig);
  std::vector<float> pose(HS_NUM_DOFS, 0.0f);
  const hs::PosedBatch hand = hs::posedMesh(prof, topo, pose.data());
  float keypoints[3 * HS_NUM_JOINTS];
  HsSkeleton sk;
  hs_skeleton(&prof.rig, hand.dofsOf(0), &sk);
  hs::handKeypoints(keypoints, prof.rig, sk);
  const int pip = 6, chain = 1;
  const double p[3] = {keypoints[pip * 3], keypoints[pip * 3 + 1], keypoints[pip * 3 + 2]};
  const double t = 0.5 * (double(prof.rig.half_height[chain][1]) + prof.rig.half_height[chain][2]);
  const double w = 0.5 * (double(prof.rig.half_width[chain][1]) + prof.rig.half_width[chain][2]);
  const double length = prof.rig.length[chain][1]; // the middle phalanx, leaving the PIP
  const double tol = hs::kKeypointSurfaceToleranceMm;
  struct Probe {
    double offset[3];
    double rows[3][3];
    double expected;
  };
  const Probe probes[] = {
      {{0, 400, 0}, {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}}, t + tol},      // above, looking down
      {{400, 0, 0}, {{0, 0, 1}, {0, 1, 0}, {-1, 0, 0}}, w + tol},      // beside, looking along -x
      {{0, 0, -400}, {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, length + tol}, // ahead, looking back
  };
  for (const Probe& probe : probes) {
    const double centre[3] = {p[0] + probe.offset[0], p[1] + probe.offset[1],
                              p[2] + probe.offset[2]};
    const hs::Camera cam = cameraAt(centre, probe.rows);
    double margins[HS_NUM_JOINTS];
    hs::keypointMargins(margins, prof.rig, sk, cam, keypoints);
    EXPECT_NEAR(margins[pip], probe.expected, 1e-4)
        << "offset " << probe.offset[0] << " " << probe.offset[1] << " " << probe.offset[2];
    EXPECT_NEAR(margins[8], tol, 1e-9); // the index fingertip, on the skin
  }
  // A surface 13.5 mm in front of the PIP (another finger over it, seen from above): hidden by
  // the model's margin (t + tol, 11.9 mm for the paper's thick index), visible by the fixed
  // 15 mm rule.
  const double centre[3] = {p[0], p[1] + 400, p[2]};
  const double down[3][3] = {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}};
  const hs::Camera cam = cameraAt(centre, down);
  double margins[HS_NUM_JOINTS];
  hs::keypointMargins(margins, prof.rig, sk, cam, keypoints);
  ASSERT_LT(margins[pip], 13.5);
  const std::vector<float> occluder(size_t(cam.width) * size_t(cam.height), 400.0f - 13.5f);
  EXPECT_FALSE(hs::projectKeypoints(cam, keypoints, occluder.data(), margins).visible[pip]);
  EXPECT_TRUE(hs::projectKeypoints(cam, keypoints, occluder.data()).visible[pip]);
}

} // namespace
