// The array front end (host/job/synthesizer.h) against its parts called directly: the serial
// evaluator's mesh (posedMesh), the rasterizer with the preset camera, the keypoints and their
// projection; a left hand mirrored; bad rows named.
// (tests/python compares the same arrays with the files `generate` writes; these run under
// the sanitizers too, which the Python tests do not.)
#include "host/eval/posed_mesh.h"
#include "host/io/exr_io.h"
#include "host/job/synthesizer.h"
#include "host/model/dofs.h"
#include "host/poses/random_poses.h"
#include "host/render/camera.h"
#include "host/render/keypoints.h"
#include "host/render/raster.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

namespace {

using hs_test::defaultProfile;

std::vector<float> somePoses(size_t n) {
  hs::RandomPoseRange range;
  return hs::randomPoses(defaultProfile(), 5, n, range);
}

TEST(Synthesizer, MeshesAndViewsEqualTheStagesCalledDirectly) {
  constexpr size_t kPoses = 5;
  constexpr int kTess = 4, kW = 40, kH = 32;
  hs::SynthesizerOptions o;
  o.tess = kTess;
  o.backend = hs::Backend::kTbb;
  hs::Synthesizer synth(o);
  const hs::Topology& topo = synth.topology();
  const std::vector<float> poses = somePoses(kPoses);
  hs::PoseArrays in;
  in.poses = poses.data();
  in.count = kPoses;
  in.first_index = 10;
  hs::ViewOptions views;
  views.cameras = "back,palm";
  views.width = kW;
  views.height = kH;
  const size_t K = synth.viewCount(views);
  ASSERT_EQ(K, 2u);
  const size_t V = topo.vertex_count, J = HS_NUM_JOINTS, P = size_t(kW) * kH;
  std::vector<float> vertices(kPoses * V * 3), normals(vertices.size()), kp3(kPoses * J * 3);
  std::vector<float> depth(kPoses * K * P), nmaps(depth.size() * 3);
  std::vector<uint8_t> part(depth.size()), visible(kPoses * K * J), left(kPoses);
  std::vector<double> kpc(kPoses * K * J * 3), kp2(kPoses * K * J * 2);
  std::vector<std::string> names;
  hs::ArrayTargets t;
  t.first = 10;
  t.count = kPoses;
  t.views = K;
  t.width = kW;
  t.height = kH;
  t.vertices = vertices.data();
  t.normals = normals.data();
  t.keypoints_hand = kp3.data();
  t.left = left.data();
  t.depth = depth.data();
  t.normal_maps = nmaps.data();
  t.part = part.data();
  t.keypoints_camera = kpc.data();
  t.keypoints_2d = kp2.data();
  t.visible = visible.data();
  t.camera_names = &names;
  synth.run(in, &views, t);

  const std::vector<hs::Camera> cams = hs::loadCameras("back,palm", kW, kH);
  hs::RasterMaps maps;
  hs::RasterScratch scratch;
  for (size_t i = 0; i < kPoses; ++i) {
    EXPECT_EQ(left[i], 0);
    // The mesh: the serial evaluator's, bit for bit (the evaluators agree exactly).
    const hs::PosedBatch ref = hs::posedMesh(defaultProfile(), topo, &poses[i * hs::kNumDofs]);
    ASSERT_EQ(std::memcmp(&vertices[i * V * 3], ref.positions.data(), V * 3 * sizeof(float)), 0);
    ASSERT_EQ(std::memcmp(&normals[i * V * 3], ref.normals.data(), V * 3 * sizeof(float)), 0);
    // Keypoints: handKeypoints of the pose's skeleton.
    HsSkeleton sk;
    hs_skeleton(&defaultProfile().rig, ref.dofsOf(0), &sk);
    float keypoints[hs::kJointFloatsPerPose];
    hs::handKeypoints(keypoints, defaultProfile().rig, sk);
    for (size_t c = 0; c < J * 3; ++c) ASSERT_EQ(kp3[i * J * 3 + c], keypoints[c]) << c;
    for (size_t v = 0; v < K; ++v) {
      const size_t rv = i * K + v;
      EXPECT_EQ(names[rv], cams[v].name);
      hs::rasterize(maps, scratch, cams[v], ref.positions.data(), ref.normals.data(), V,
                    topo.indices.data(), topo.triangle_count, topo.part_ids.data());
      ASSERT_EQ(std::memcmp(&depth[rv * P], maps.depth.data(), P * sizeof(float)), 0);
      size_t hand_pixels = 0;
      for (size_t p = 0; p < P; ++p) hand_pixels += std::isfinite(depth[rv * P + p]) ? 1 : 0;
      EXPECT_GT(hand_pixels, 0u) << "the hand is not in view " << v; // not a vacuous compare
      ASSERT_EQ(std::memcmp(&nmaps[rv * P * 3], maps.normal.data(), P * 3 * sizeof(float)), 0);
      for (size_t p = 0; p < P; ++p) ASSERT_EQ(part[rv * P + p], maps.part[p]);
      // Camera-space keypoints: the camera transform of the hand-space ones.
      for (size_t j = 0; j < J; ++j) {
        const double ph[3] = {keypoints[j * 3], keypoints[j * 3 + 1], keypoints[j * 3 + 2]};
        const std::array<double, 3> pc = cams[v].toCamera(ph);
        for (size_t c = 0; c < 3; ++c) EXPECT_EQ(kpc[(rv * J + j) * 3 + c], pc[c]);
        if (pc[2] > 0) {
          const std::array<double, 2> uv = cams[v].project(pc);
          EXPECT_EQ(kp2[(rv * J + j) * 2], uv[0]);
          EXPECT_EQ(kp2[(rv * J + j) * 2 + 1], uv[1]);
        } else {
          EXPECT_TRUE(std::isnan(kp2[(rv * J + j) * 2]));
        }
      }
    }
  }
}

TEST(Synthesizer, LeftHandIsTheRightMirroredAndBadRowsAreNamed) {
  hs::SynthesizerOptions o;
  o.tess = 3;
  o.backend = hs::Backend::kSerial;
  hs::Synthesizer right(o);
  o.hand = hs::HandSide::kLeft;
  hs::Synthesizer left(o);
  const std::vector<float> poses = somePoses(2);
  const size_t V = right.topology().vertex_count;
  std::vector<float> a(2 * V * 3), b(a.size());
  std::vector<uint8_t> flags(2);
  hs::PoseArrays in;
  in.poses = poses.data();
  in.count = 2;
  hs::ArrayTargets t;
  t.count = 2;
  t.vertices = a.data();
  right.run(in, nullptr, t);
  t.vertices = b.data();
  t.left = flags.data();
  left.run(in, nullptr, t);
  EXPECT_EQ(flags[0], 1);
  EXPECT_EQ(flags[1], 1);
  for (size_t k = 0; k < a.size(); ++k) ASSERT_EQ(b[k], k % 3 == 0 ? -a[k] : a[k]) << k;

  std::vector<float> bad = poses;
  bad[hs::kNumDofs + size_t(hs::findDof("ring_pip_flex"))] = 400.0f;
  in.poses = bad.data();
  try {
    right.run(in, nullptr, t);
    FAIL() << "a pose outside the limits was accepted";
  } catch (const hs::Error& e) {
    EXPECT_NE(std::string(e.what()).find("row 2, column 'ring_pip_flex'"), std::string::npos)
        << e.what();
  }
}

} // namespace
