// Cameras: projection, presets (rigidity, orientation, framing of the default hand and its
// +-30 deg rotations), keypoint projection, camera files and their errors, image sizes.
#include "host/render/camera.h"

#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/pose_io.h"
#include "host/util/error.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

using hs_test::TempDir;

namespace fs = std::filesystem;
using nlohmann::json;

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

// Message of the hs::Error thrown by f, or "" if none.
template <class F> std::string errorOf(F&& f) {
  try {
    f();
  } catch (const hs::Error& e) {
    return e.what();
  }
  return "";
}

struct Hand {
  std::vector<float> pos, nrm, joints;
};

bool isForearm(const hs::Topology& topo, size_t v) {
  return hs::partNames()[topo.part_ids[v]] == std::string("forearm");
}

Hand handMesh(const hs::HandProfile& prof, const hs::Topology& topo, const float* pose_file) {
  hs::PosedBatch hand = hs::posedMesh(prof, topo, pose_file);
  Hand h;
  h.pos = std::move(hand.positions);
  h.nrm = std::move(hand.normals);
  h.joints = std::move(hand.joints);
  return h;
}

std::vector<float> restPose(const hs::HandProfile& prof, double rx = 0, double ry = 0,
                            double rz = 0) {
  std::vector<float> pose(prof.rest.begin(), prof.rest.end());
  pose[HS_DOF_ROT_X] = float(rx);
  pose[HS_DOF_ROT_X + 1] = float(ry);
  pose[HS_DOF_ROT_X + 2] = float(rz);
  return pose;
}

TEST(Camera, ToCameraAndProject) {
  hs::Camera cam;
  cam.fx = 200;
  cam.fy = 180;
  cam.cx = 64;
  cam.cy = 48;
  // Rotation by 90 deg about z, then translation (1, 2, 300).
  cam.camera_from_hand = {0, -1, 0, 1, 1, 0, 0, 2, 0, 0, 1, 300, 0, 0, 0, 1};
  const double p[3] = {3, 5, -7};
  const std::array<double, 3> c = cam.toCamera(p);
  EXPECT_DOUBLE_EQ(c[0], -5 + 1);
  EXPECT_DOUBLE_EQ(c[1], 3 + 2);
  EXPECT_DOUBLE_EQ(c[2], -7 + 300);
  const std::array<double, 2> uv = cam.project(c);
  EXPECT_DOUBLE_EQ(uv[0], 200 * -4.0 / 293 + 64);
  EXPECT_DOUBLE_EQ(uv[1], 180 * 5.0 / 293 + 48);
}

TEST(Camera, PresetNamesInOrder) {
  EXPECT_EQ(hs::cameraPresetNames(),
            (std::vector<std::string>{"back", "palm", "thumb", "little", "tips"}));
}

TEST(Camera, PresetsAreRigidLookAtTheHandAndScaleWithTheImage) {
  // Expected optical axis (camera z) in hand space per preset.
  const double axes[5][3] = {{0, -1, 0}, {0, 1, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 0, 1}};
  for (size_t k = 0; k < 5; ++k) {
    const std::string name = hs::cameraPresetNames()[k];
    for (auto size : {std::array<int, 2>{256, 256}, std::array<int, 2>{320, 200}}) {
      const hs::Camera cam = hs::presetCamera(name, size[0], size[1]);
      SCOPED_TRACE(name + " " + std::to_string(size[0]) + "x" + std::to_string(size[1]));
      EXPECT_EQ(cam.name, name);
      EXPECT_EQ(cam.width, size[0]);
      EXPECT_EQ(cam.height, size[1]);
      EXPECT_EQ(cam.fx, cam.fy);
      EXPECT_DOUBLE_EQ(cam.cx, size[0] / 2.0);
      EXPECT_DOUBLE_EQ(cam.cy, size[1] / 2.0);
      const auto& m = cam.camera_from_hand;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          double d = 0;
          for (int c = 0; c < 3; ++c) d += m[i * 4 + c] * m[j * 4 + c];
          EXPECT_NEAR(d, i == j ? 1 : 0, 1e-12);
        }
      const double det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
                         m[2] * (m[4] * m[9] - m[5] * m[8]);
      EXPECT_NEAR(det, 1, 1e-12);
      EXPECT_EQ(m[12], 0);
      EXPECT_EQ(m[13], 0);
      EXPECT_EQ(m[14], 0);
      EXPECT_EQ(m[15], 1);
      for (int c = 0; c < 3; ++c) EXPECT_EQ(m[8 + c], axes[k][c]);
      // The rest box centre is on the optical axis, in front.
      const double target[3] = {-30.16, -15.23, -81.55};
      const auto t = cam.toCamera(target);
      EXPECT_NEAR(t[0], 0, 1e-9);
      EXPECT_NEAR(t[1], 0, 1e-9);
      EXPECT_GT(t[2], 300);
      const auto uv = cam.project(t);
      EXPECT_NEAR(uv[0], cam.cx, 1e-9);
      EXPECT_NEAR(uv[1], cam.cy, 1e-9);
    }
    // fx scales with min(width, height).
    EXPECT_DOUBLE_EQ(hs::presetCamera(name, 512, 300).fx, hs::presetCamera(name, 300, 300).fx);
    EXPECT_DOUBLE_EQ(hs::presetCamera(name, 128, 128).fx * 2, hs::presetCamera(name, 256, 256).fx);
  }
  // Image orientation: from the back the thumb (-x) is on the left, fingers up; from the palm
  // the thumb is on the right.
  const double thumb_side[3] = {-60, 0, -82}, fingers[3] = {-27, 0, -170};
  const hs::Camera back = hs::presetCamera("back", 256, 256);
  EXPECT_LT(back.project(back.toCamera(thumb_side))[0], 128);
  EXPECT_LT(back.project(back.toCamera(fingers))[1], 128);
  const hs::Camera palm = hs::presetCamera("palm", 256, 256);
  EXPECT_GT(palm.project(palm.toCamera(thumb_side))[0], 128);
  EXPECT_LT(palm.project(palm.toCamera(fingers))[1], 128);
  // Unknown names list the presets; bad sizes name the camera.
  const std::string msg = errorOf([] { hs::presetCamera("side", 256, 256); });
  EXPECT_NE(msg.find("\"side\""), std::string::npos) << msg;
  EXPECT_NE(msg.find("back, palm, thumb, little, tips"), std::string::npos) << msg;
  EXPECT_NE(errorOf([] { hs::presetCamera("back", 0, 256); }).find("back"), std::string::npos);
}

TEST(Camera, PresetTargetIsRestBoxCentre) {
  // The presets hard-code the rest box centre of the default profile's hand (its forearm stub
  // aside): recompute it.
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::Topology topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
  const Hand h = handMesh(prof, topo, restPose(prof).data());
  double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9};
  for (size_t v = 0; v < topo.vertex_count; ++v)
    for (int k = 0; k < 3; ++k) {
      if (isForearm(topo, v)) continue;
      lo[k] = std::min(lo[k], double(h.pos[v * 3 + k]));
      hi[k] = std::max(hi[k], double(h.pos[v * 3 + k]));
    }
  const double centre[3] = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
  for (const std::string& name : hs::cameraPresetNames()) {
    const auto c = hs::presetCamera(name, 256, 256).toCamera(centre);
    EXPECT_LT(std::hypot(c[0], c[1]), 1.0) << name << ": profile changed, re-measure kTarget";
  }
}

// Smallest distance of any hand vertex's projection from the image border, over the min image
// side (the presets frame the hand to the wrist: the forearm stub may leave the image).
double frameMargin(const hs::Camera& cam, const hs::Topology& topo, const std::vector<float>& pos) {
  double margin = 1e9;
  for (size_t v = 0; v < pos.size() / 3; ++v) {
    if (isForearm(topo, v)) continue;
    const double p[3] = {pos[v * 3], pos[v * 3 + 1], pos[v * 3 + 2]};
    const auto c = cam.toCamera(p);
    EXPECT_GT(c[2], 100);
    const auto uv = cam.project(c);
    margin = std::min({margin, uv[0], cam.width - uv[0], uv[1], cam.height - uv[1]});
  }
  return margin / std::min(cam.width, cam.height);
}

TEST(Camera, PresetsFrameRotatedGestures) {
  // Every gesture x rot_x, rot_y, rot_z in {-30, 0, 30} deg (the range of data/poses.csv): the
  // worst vertex keeps 10..15% of the image from the border (presets are tuned to ~12%); the
  // rest pose, far from the worst case, keeps more.
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::Topology topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
  const hs::PoseBatch gestures =
      hs::readPoses(std::string(HANDSYNTH_SOURCE_DIR) + "/data/gestures.csv", prof);
  std::vector<std::vector<float>> meshes;
  for (size_t g = 0; g < gestures.count; ++g)
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (int c = -1; c <= 1; ++c) {
          std::vector<float> pose(gestures.pose(g), gestures.pose(g) + hs::kNumDofs);
          pose[HS_DOF_ROT_X] = 30.f * a;
          pose[HS_DOF_ROT_X + 1] = 30.f * b;
          pose[HS_DOF_ROT_X + 2] = 30.f * c;
          meshes.push_back(handMesh(prof, topo, pose.data()).pos);
        }
  const std::vector<float> rest = handMesh(prof, topo, restPose(prof).data()).pos;
  for (const std::string& name : hs::cameraPresetNames())
    for (auto size : {std::array<int, 2>{256, 256}, std::array<int, 2>{320, 240}}) {
      const hs::Camera cam = hs::presetCamera(name, size[0], size[1]);
      double worst = 1e9;
      for (const auto& m : meshes) worst = std::min(worst, frameMargin(cam, topo, m));
      EXPECT_GE(worst, 0.10) << name;
      // Square images: not framed wider than needed (non-square ones have room to spare along
      // the long side, and the worst direction may be that one).
      if (size[0] == size[1]) {
        EXPECT_LE(worst, 0.15) << name;
      }
      EXPECT_GE(frameMargin(cam, topo, rest), 0.2) << name;
    }
}

TEST(Camera, KeypointProjectionIsKTimesPOverZ) {
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::Topology topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
  for (auto rot : {std::array<double, 3>{0, 0, 0}, std::array<double, 3>{25, -30, 10}}) {
    const Hand h = handMesh(prof, topo, restPose(prof, rot[0], rot[1], rot[2]).data());
    for (const std::string& name : hs::cameraPresetNames()) {
      const hs::Camera cam = hs::presetCamera(name, 256, 192);
      const auto& m = cam.camera_from_hand;
      for (int j = 0; j < HS_NUM_JOINTS; ++j) {
        const double p[3] = {h.joints[j * 3], h.joints[j * 3 + 1], h.joints[j * 3 + 2]};
        // By hand: p_cam = R p + t, then K p_cam / z.
        double pc[3];
        for (int r = 0; r < 3; ++r)
          pc[r] = m[r * 4] * p[0] + m[r * 4 + 1] * p[1] + m[r * 4 + 2] * p[2] + m[r * 4 + 3];
        const double u = (cam.fx * pc[0] + cam.cx * pc[2]) / pc[2];
        const double v = (cam.fy * pc[1] + cam.cy * pc[2]) / pc[2];
        const auto c = cam.toCamera(p);
        for (int r = 0; r < 3; ++r) EXPECT_NEAR(c[r], pc[r], 1e-9);
        const auto uv = cam.project(c);
        EXPECT_NEAR(uv[0], u, 1e-9) << name << " joint " << j;
        EXPECT_NEAR(uv[1], v, 1e-9) << name << " joint " << j;
        EXPECT_GT(uv[0], 0.1 * cam.width);
        EXPECT_LT(uv[0], 0.9 * cam.width);
        EXPECT_GT(uv[1], 0.1 * cam.height);
        EXPECT_LT(uv[1], 0.9 * cam.height);
      }
    }
  }
}

json cameraJson(const hs::Camera& cam, bool with_size = true) {
  json j = {{"name", cam.name}, {"fx", cam.fx}, {"fy", cam.fy}, {"cx", cam.cx}, {"cy", cam.cy}};
  if (with_size) {
    j["width"] = cam.width;
    j["height"] = cam.height;
  }
  j["camera_from_hand"] =
      std::vector<double>(cam.camera_from_hand.begin(), cam.camera_from_hand.end());
  return j;
}

void expectSameCamera(const hs::Camera& a, const hs::Camera& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.fx, b.fx);
  EXPECT_EQ(a.fy, b.fy);
  EXPECT_EQ(a.cx, b.cx);
  EXPECT_EQ(a.cy, b.cy);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.camera_from_hand, b.camera_from_hand);
}

TEST(Camera, LoadCamerasPresetSpecs) {
  EXPECT_EQ(hs::loadCameras("all", 64, 48).size(), 5u);
  const auto two = hs::loadCameras("tips,back", 64, 48);
  ASSERT_EQ(two.size(), 2u);
  expectSameCamera(two[0], hs::presetCamera("tips", 64, 48));
  expectSameCamera(two[1], hs::presetCamera("back", 64, 48));
  std::string msg = errorOf([] { hs::loadCameras("back,nope", 64, 48); });
  EXPECT_NE(msg.find("\"nope\""), std::string::npos) << msg;
  EXPECT_NE(msg.find("back, palm, thumb, little, tips"), std::string::npos) << msg;
  EXPECT_NE(errorOf([] { hs::loadCameras("back,back", 64, 48); }).find("twice"), std::string::npos);
  EXPECT_FALSE(errorOf([] { hs::loadCameras("", 64, 48); }).empty());
  EXPECT_FALSE(errorOf([] { hs::loadCameras("back,", 64, 48); }).empty());
  msg = errorOf([] { hs::loadCameras("/nonexistent/cams.json", 64, 48); });
  EXPECT_NE(msg.find("/nonexistent/cams.json"), std::string::npos) << msg;
}

TEST(Camera, JsonFileRoundTripSingleAndList) {
  TempDir tmp;
  hs::Camera a = hs::presetCamera("thumb", 320, 240);
  a.name = "left_rig";
  a.fx = 301.123456789;
  a.cy = 117.25;
  hs::Camera b = hs::presetCamera("palm", 100, 80);
  b.name = "under.cam-2";
  // Single object.
  writeText(tmp.file("one.json"), cameraJson(a).dump(2));
  auto cams = hs::loadCameras(tmp.file("one.json"), 1, 1);
  ASSERT_EQ(cams.size(), 1u);
  expectSameCamera(cams[0], a);
  // A list; the second without width/height takes the given size.
  writeText(tmp.file("two.json"), json::array({cameraJson(a), cameraJson(b, false)}).dump());
  cams = hs::loadCameras(tmp.file("two.json"), 100, 80);
  ASSERT_EQ(cams.size(), 2u);
  expectSameCamera(cams[0], a);
  expectSameCamera(cams[1], b);
  // A file without the .json extension is still read as a file.
  writeText(tmp.file("cams"), cameraJson(a).dump());
  ASSERT_EQ(hs::loadCameras(tmp.file("cams"), 1, 1).size(), 1u);
}

TEST(Camera, JsonFileErrorsNameFileCameraAndField) {
  TempDir tmp;
  const hs::Camera good = hs::presetCamera("back", 64, 64);
  auto expectError = [&](const json& doc, const std::string& camera, const std::string& field,
                         const std::string& what) {
    const std::string path = tmp.file("bad.json");
    writeText(path, doc.dump());
    const std::string msg = errorOf([&] { hs::loadCameras(path, 64, 64); });
    SCOPED_TRACE(msg);
    ASSERT_FALSE(msg.empty()) << doc.dump();
    EXPECT_NE(msg.find(path), std::string::npos);
    EXPECT_NE(msg.find(camera), std::string::npos);
    EXPECT_NE(msg.find("\"" + field + "\""), std::string::npos);
    EXPECT_NE(msg.find(what), std::string::npos);
  };
  json j = cameraJson(good);
  j.erase("fx");
  expectError(j, "camera 0", "fx", "missing");
  expectError(json::array({cameraJson(good), j}), "camera 1", "fx", "missing");
  j = cameraJson(good);
  j["width"] = -5;
  expectError(j, "camera 0", "width", "out of range");
  j = cameraJson(good);
  j["height"] = 12.5;
  expectError(j, "camera 0", "height", "integer");
  j = cameraJson(good);
  j["fy"] = 0;
  expectError(j, "camera 0", "fy", "must be in (0, 1e6]");
  j = cameraJson(good);
  j["fx"] = 1e308; // finite in double, garbage in every float projection
  expectError(j, "camera 0", "fx", "must be in (0, 1e6]");
  j = cameraJson(good);
  j["cx"] = "32";
  expectError(j, "camera 0", "cx", "not a number");
  // Non-rigid: a scaled rotation, a mirror, a projective last row, too few entries.
  j = cameraJson(good);
  for (int k : {0, 1, 2}) j["camera_from_hand"][k] = j["camera_from_hand"][k].get<double>() * 1.1;
  expectError(j, "camera 0", "camera_from_hand", "not rigid");
  j = cameraJson(good);
  for (int k : {0, 1, 2, 3}) j["camera_from_hand"][k] = -j["camera_from_hand"][k].get<double>();
  expectError(j, "camera 0", "camera_from_hand", "determinant");
  j = cameraJson(good);
  j["camera_from_hand"][14] = 0.01;
  expectError(j, "camera 0", "camera_from_hand", "last row");
  j = cameraJson(good);
  j["camera_from_hand"].erase(15);
  expectError(j, "camera 0", "camera_from_hand", "16 numbers");
  // A rotation off by less than the tolerance is accepted.
  j = cameraJson(good);
  j["camera_from_hand"][0] = j["camera_from_hand"][0].get<double>() + 2e-5;
  writeText(tmp.file("ok.json"), j.dump());
  EXPECT_EQ(hs::loadCameras(tmp.file("ok.json"), 64, 64).size(), 1u);
  // Names: missing, unsafe for file names, duplicate; unknown fields.
  j = cameraJson(good);
  j.erase("name");
  expectError(j, "camera 0", "name", "missing");
  j = cameraJson(good);
  j["name"] = "a/b";
  expectError(j, "camera 0", "name", "letters");
  expectError(json::array({cameraJson(good), cameraJson(good)}), "camera 1", "name", "duplicate");
  j = cameraJson(good);
  j["fX"] = 3;
  expectError(j, "camera 0", "fX", "unknown field");
  // Not JSON at all.
  writeText(tmp.file("broken.json"), "{\"name\": ");
  const std::string msg = errorOf([&] { hs::loadCameras(tmp.file("broken.json"), 64, 64); });
  EXPECT_NE(msg.find(tmp.file("broken.json")), std::string::npos) << msg;
  EXPECT_NE(msg.find("not valid JSON"), std::string::npos) << msg;
}

TEST(Camera, ParseSize) {
  EXPECT_EQ(hs::parseImageSize("256x256"), (std::array<int, 2>{256, 256}));
  EXPECT_EQ(hs::parseImageSize("640x480"), (std::array<int, 2>{640, 480}));
  EXPECT_EQ(hs::parseImageSize("1x8192"), (std::array<int, 2>{1, 8192}));
  for (const char* bad : {"", "256", "x256", "256x", "0x10", "8193x1", "-1x5", "abcxdef",
                          "256x256x3", " 256x256", "256 x 256", "99999999999x1"}) {
    const std::string msg = errorOf([&] { hs::parseImageSize(bad); });
    EXPECT_NE(msg.find(std::string("\"") + bad + "\""), std::string::npos) << bad << ": " << msg;
    EXPECT_NE(msg.find("WxH"), std::string::npos) << msg;
  }
}

} // namespace
