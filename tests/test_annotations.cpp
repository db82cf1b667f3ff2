// Keypoint annotations in manifest.jsonl against the files they describe: 2D positions equal
// K * camera_from_hand * keypoint, camera-space keypoints equal camera_from_hand * keypoint, and
// each visibility flag follows the documented rule applied to the written depth map (Z channel
// read back with OpenEXR).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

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

constexpr double kMarginMm = 15.0; // README: visible unless the surface is > 15 mm in front

std::vector<float> readZ(const std::string& path, int& width, int& height) {
  Imf::InputFile file(path.c_str());
  Imath::Box2i dw = file.header().dataWindow();
  width = dw.max.x - dw.min.x + 1;
  height = dw.max.y - dw.min.y + 1;
  std::vector<float> z(size_t(width) * size_t(height));
  Imf::FrameBuffer fb;
  fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(z.data()), sizeof(float),
                            sizeof(float) * size_t(width)));
  file.setFrameBuffer(fb);
  file.readPixels(dw.min.y, dw.max.y);
  return z;
}

TEST(Annotations, KeypointsProjectAndVisibilityFollowsDepthMap) {
  char tmpl[] = "/tmp/handsynth_annot_XXXXXX";
  std::string dir = mkdtemp(tmpl);
  std::string cmd = std::string(HANDSYNTH_CLI) + " generate --poses " + HANDSYNTH_SOURCE_DIR +
                    "/data/gestures.csv --mesh none --camera all --quiet --out " + dir + " 2>&1";
  int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd;

  std::ifstream manifest(dir + "/manifest.jsonl");
  size_t checked = 0, visible = 0, hidden = 0;
  for (std::string line; std::getline(manifest, line);) {
    nlohmann::json rec = nlohmann::json::parse(line);
    const auto& hand = rec["keypoints_hand"];
    ASSERT_EQ(hand.size(), 21u);
    ASSERT_EQ(rec["views"].size(), 5u);
    for (const auto& view : rec["views"]) {
      const auto& cam = view["camera"];
      double fx = cam["fx"], fy = cam["fy"], cx = cam["cx"], cy = cam["cy"];
      std::vector<double> m = cam["camera_from_hand"].get<std::vector<double>>();
      ASSERT_EQ(m.size(), 16u);
      int w = 0, h = 0;
      std::vector<float> z = readZ(dir + "/" + view["file"].get<std::string>(), w, h);
      EXPECT_EQ(w, cam["width"].get<int>());
      EXPECT_EQ(h, cam["height"].get<int>());
      for (int j = 0; j < 21; ++j) {
        // Keypoints are float32 values written as their shortest decimal: read them back as
        // float, then compute in double as the writer does.
        double p[3] = {hand[j][0].get<float>(), hand[j][1].get<float>(), hand[j][2].get<float>()};
        double c[3];
        for (int r = 0; r < 3; ++r)
          c[r] = m[r * 4] * p[0] + m[r * 4 + 1] * p[1] + m[r * 4 + 2] * p[2] + m[r * 4 + 3];
        for (int r = 0; r < 3; ++r)
          EXPECT_NEAR(view["keypoints_camera"][j][r].get<double>(), c[r], 1e-6);
        ASSERT_GT(c[2], 0.0);
        double u = fx * c[0] / c[2] + cx, v = fy * c[1] / c[2] + cy;
        EXPECT_NEAR(view["keypoints_2d"][j][0].get<double>(), u, 1e-6);
        EXPECT_NEAR(view["keypoints_2d"][j][1].get<double>(), v, 1e-6);
        bool inside = u >= 0 && v >= 0 && u < w && v < h;
        bool expect = false;
        if (inside) {
          float depth = z[size_t(int(v)) * size_t(w) + size_t(int(u))];
          expect = !(double(depth) < c[2] - kMarginMm);
        }
        EXPECT_EQ(view["visible"][j].get<bool>(), expect)
            << rec["id"] << " " << cam["name"] << " keypoint " << j;
        (expect ? visible : hidden)++;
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

} // namespace
