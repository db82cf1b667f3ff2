// Keypoint annotations in manifest.jsonl against the files they describe: the camera-space
// keypoints, 2D positions and visibility flags of each view equal hs::projectKeypoints (whose
// pinhole projection and visibility rule tests/unit/test_keypoints.cpp checks against closed form)
// applied to the manifest's camera and hand keypoints and to the depth map written for that
// view (Z channel read back independently with OpenEXR).
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/render/camera.h"
#include "host/render/keypoints.h"
#include "tests/exr_test_support.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <vector>

namespace fs = std::filesystem;

namespace {

using hs_test::readZ;

TEST(Annotations, KeypointsProjectAndVisibilityFollowsDepthMap) {
  char tmpl[] = "/tmp/handsynth_annot_XXXXXX";
  std::string dir = mkdtemp(tmpl);
  std::string cmd = std::string(HANDSYNTH_CLI) + " generate --poses " + HANDSYNTH_SOURCE_DIR +
                    "/data/gestures.csv --mesh none --camera all --quiet --out " + dir + " 2>&1";
  int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd;

  std::ifstream manifest(dir + "/manifest.jsonl");
  const hs::HandProfile prof = hs::loadProfile("default");
  size_t checked = 0, visible = 0, hidden = 0;
  for (std::string line; std::getline(manifest, line);) {
    nlohmann::json rec = nlohmann::json::parse(line);
    const auto& hand = rec["keypoints_hand"];
    ASSERT_EQ(hand.size(), 21u);
    ASSERT_EQ(rec["views"].size(), 5u);
    // Keypoints are float32 values written as their shortest decimal: read them back as float.
    std::vector<float> joints(21 * 3);
    for (int j = 0; j < 21; ++j)
      for (int r = 0; r < 3; ++r) joints[size_t(j * 3 + r)] = hand[j][r].get<float>();
    // The pose as the manifest gives it (file units, shortest round-trip decimals).
    float pose[HS_NUM_DOFS], dofs[HS_NUM_DOFS];
    for (int d = 0; d < HS_NUM_DOFS; ++d)
      pose[d] = rec["dofs"][hs::dofTable()[d].name].get<float>();
    hs::poseToKernelUnits(dofs, pose);
    HsSkeleton sk;
    hs_skeleton(&prof.rig, dofs, &sk);
    for (const auto& view : rec["views"]) {
      const auto& json_cam = view["camera"];
      hs::Camera cam;
      cam.name = json_cam["name"].get<std::string>();
      cam.fx = json_cam["fx"];
      cam.fy = json_cam["fy"];
      cam.cx = json_cam["cx"];
      cam.cy = json_cam["cy"];
      cam.width = json_cam["width"];
      cam.height = json_cam["height"];
      std::vector<double> m = json_cam["camera_from_hand"].get<std::vector<double>>();
      ASSERT_EQ(m.size(), 16u);
      std::copy(m.begin(), m.end(), cam.camera_from_hand.begin());
      int w = 0, h = 0;
      std::vector<float> z = readZ(dir + "/" + view["file"].get<std::string>(), w, h);
      ASSERT_EQ(w, cam.width);
      ASSERT_EQ(h, cam.height);
      double margins[21];
      hs::keypointMargins(margins, prof.rig, sk, cam, joints.data());
      const hs::ViewKeypoints want = hs::projectKeypoints(cam, joints.data(), z.data(), margins);
      for (int j = 0; j < 21; ++j) {
        const size_t k = size_t(j);
        ASSERT_TRUE(want.in_front[k]) << rec["id"] << " " << cam.name << " keypoint " << j;
        for (int r = 0; r < 3; ++r)
          EXPECT_NEAR(view["keypoints_camera"][j][r].get<double>(), want.camera[k][size_t(r)],
                      1e-6);
        EXPECT_NEAR(view["keypoints_2d"][j][0].get<double>(), want.pixel[k][0], 1e-6);
        EXPECT_NEAR(view["keypoints_2d"][j][1].get<double>(), want.pixel[k][1], 1e-6);
        EXPECT_EQ(view["visible"][j].get<bool>(), want.visible[k])
            << rec["id"] << " " << cam.name << " keypoint " << j;
        (want.visible[k] ? visible : hidden)++;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 13u * 5u * 21u);
  // Both outcomes occur (a fist hides its fingertips from the back camera, an open hand seen
  // from the back shows its knuckles).
  EXPECT_GT(visible, 0u);
  EXPECT_GT(hidden, 0u);
  fs::remove_all(dir);
}

// A keypoints-only data set: whatever maps are written (none, none with a preview of the first
// view), every record lists every view with its camera, 2-D keypoints, visibility and box,
// the same as the run that writes EXR maps (whose visibility the test above checks against
// the written depth): sampled views and preset cameras.
TEST(Annotations, EveryViewIsRecordedWhateverMapsAreWritten) {
  hs_test::TempDir dir;
  const std::string gestures = hs_test::dataFile("gestures.csv");
  const struct {
    const char* name;
    std::string cameras;
    size_t views;
  } cases[] = {{"sampled", "--views 2 --camera-seed 5", 2}, {"presets", "--camera all", 5}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string base = "generate --poses " + gestures + " --mesh none --size 96x80 " +
                             c.cameras + " --quiet --out " + dir.file(c.name);
    const struct {
      const char* suffix;
      const char* args;
    } runs[] = {
        {"_exr", " --maps exr"}, {"_none", " --maps none"}, {"_preview", " --maps none --preview"}};
    for (const auto& r : runs) {
      const hs_test::CliRun run = hs_test::runCli(base + r.suffix + r.args);
      ASSERT_EQ(run.status, 0) << run.output;
    }
    const std::vector<nlohmann::json> ref = hs_test::readManifestRecords(dir.file(c.name) + "_exr");
    ASSERT_EQ(ref.size(), 13u);
    for (const char* suffix : {"_none", "_preview"}) {
      SCOPED_TRACE(suffix);
      const std::vector<nlohmann::json> got =
          hs_test::readManifestRecords(dir.file(c.name) + suffix);
      ASSERT_EQ(got.size(), ref.size());
      for (size_t i = 0; i < ref.size(); ++i) {
        ASSERT_EQ(ref[i]["views"].size(), c.views);
        ASSERT_TRUE(got[i].contains("views")) << "pose " << i;
        ASSERT_EQ(got[i]["views"].size(), c.views) << "pose " << i;
        for (size_t v = 0; v < c.views; ++v) {
          const nlohmann::json &a = ref[i]["views"][v], &b = got[i]["views"][v];
          EXPECT_FALSE(b.contains("file"));
          for (const char* key : {"camera", "bbox", "keypoints_camera", "keypoints_2d", "visible"})
            EXPECT_EQ(b[key], a[key]) << "pose " << i << " view " << v << " " << key;
        }
      }
    }
  }
}

} // namespace
