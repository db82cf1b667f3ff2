// Left hands (issue 10, `generate --hand left|both`): a left hand is the right hand mirrored in
// hand-space x. Checked against the right hand's own outputs reflected here: PLY vertices and
// normals, faces wound the other way (so the mesh is still closed and outward), part ids,
// keypoints, penetration; and the maps: each view is the mirror image of the right hand's.
#include "host/io/mesh_io.h"
#include "host/model/topology.h"
#include "tests/exr_test_support.h"
#include "tests/hand_geometry_support.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace {

using hs_test::TempDir;

TEST(LeftHand, IsTheRightHandMirroredWithOutwardFacesKeypointsAndMirroredViews) {
  TempDir dir;
  const std::string gestures = hs_test::dataFile("gestures.csv");
  for (const char* hand : {"right", "left"}) {
    const hs_test::CliRun r =
        hs_test::runCli("generate --poses " + gestures + " --hand " + hand +
                        " --camera all --size 128x96 --quiet --out " + dir.file(hand));
    ASSERT_EQ(r.status, 0) << r.output;
  }
  const std::vector<nlohmann::json> right = hs_test::readManifestRecords(dir.file("right")),
                                    left = hs_test::readManifestRecords(dir.file("left"));
  ASSERT_EQ(right.size(), 13u);
  ASSERT_EQ(left.size(), 13u);
  size_t views = 0, differ = 0, pixels = 0;
  for (size_t i = 0; i < right.size(); ++i) {
    SCOPED_TRACE(right[i]["id"].get<std::string>());
    EXPECT_EQ(left[i]["side"], "left");
    // The mesh: every vertex and normal reflected, every triangle wound the other way.
    const hs::MeshData mr =
        hs::readPly(dir.file("right/") + right[i]["files"]["mesh"].get<std::string>());
    const hs::MeshData ml =
        hs::readPly(dir.file("left/") + left[i]["files"]["mesh"].get<std::string>());
    ASSERT_EQ(ml.positions.size(), mr.positions.size());
    for (size_t k = 0; k < mr.positions.size(); ++k) {
      const float sign = k % 3 == 0 ? -1.0f : 1.0f;
      ASSERT_EQ(ml.positions[k], sign * mr.positions[k]) << k;
      ASSERT_EQ(ml.normals[k], sign * mr.normals[k]) << k;
    }
    EXPECT_EQ(ml.part_ids, mr.part_ids);
    ASSERT_EQ(ml.indices.size(), mr.indices.size());
    for (size_t t = 0; t < mr.indices.size(); t += 3) {
      ASSERT_EQ(ml.indices[t], mr.indices[t]);
      ASSERT_EQ(ml.indices[t + 1], mr.indices[t + 2]);
      ASSERT_EQ(ml.indices[t + 2], mr.indices[t + 1]);
    }
    // Closed and outward as the right one: positive volume, no normal against its faces.
    double vol = 0;
    std::vector<hs_test::D3> area(ml.positions.size() / 3);
    for (size_t t = 0; t < ml.indices.size(); t += 3) {
      const hs_test::D3 a = hs_test::loadD3(&ml.positions[ml.indices[t] * 3]),
                        b = hs_test::loadD3(&ml.positions[ml.indices[t + 1] * 3]),
                        c = hs_test::loadD3(&ml.positions[ml.indices[t + 2] * 3]);
      vol += dot(a, cross(b, c)) / 6.0;
      const hs_test::D3 fn = cross(b - a, c - a);
      for (int k = 0; k < 3; ++k)
        area[ml.indices[t + size_t(k)]] = area[ml.indices[t + size_t(k)]] + fn;
    }
    EXPECT_GT(vol, 3e5); // mm^3: the whole hand with its forearm (about 448 cm^3)
    size_t inward = 0;
    for (size_t v = 0; v < area.size(); ++v)
      if (norm(area[v]) > 1e-9 && dot(area[v], hs_test::loadD3(&ml.normals[v * 3])) <= 0) ++inward;
    EXPECT_EQ(inward, 0u);
    // Keypoints and penetration.
    for (int j = 0; j < 21; ++j)
      for (int c = 0; c < 3; ++c)
        EXPECT_EQ(left[i]["keypoints_hand"][size_t(j)][size_t(c)].get<float>(),
                  (c == 0 ? -1.0f : 1.0f) *
                      right[i]["keypoints_hand"][size_t(j)][size_t(c)].get<float>());
    EXPECT_EQ(left[i]["penetration_mm"], right[i]["penetration_mm"]);
    // Every view: the mirror image (u -> width - u), the same depths.
    for (size_t v = 0; v < right[i]["views"].size(); ++v) {
      const nlohmann::json &vr = right[i]["views"][v], &vl = left[i]["views"][v];
      const int w = vr["camera"]["width"];
      for (int j = 0; j < 21; ++j) {
        if (vr["keypoints_2d"][size_t(j)].is_null()) continue;
        EXPECT_NEAR(vl["keypoints_2d"][size_t(j)][0].get<double>(),
                    w - vr["keypoints_2d"][size_t(j)][0].get<double>(), 1e-6);
        EXPECT_NEAR(vl["keypoints_2d"][size_t(j)][1].get<double>(),
                    vr["keypoints_2d"][size_t(j)][1].get<double>(), 1e-6);
        EXPECT_NEAR(vl["keypoints_camera"][size_t(j)][2].get<double>(),
                    vr["keypoints_camera"][size_t(j)][2].get<double>(), 1e-6);
      }
      int wr = 0, hr = 0, wl = 0, hl = 0;
      const std::vector<float> zr =
          hs_test::readZ(dir.file("right/") + vr["file"].get<std::string>(), wr, hr);
      const std::vector<float> zl =
          hs_test::readZ(dir.file("left/") + vl["file"].get<std::string>(), wl, hl);
      ASSERT_EQ(wl, wr);
      for (int y = 0; y < hr; ++y)
        for (int x = 0; x < wr; ++x) {
          const float a = zr[size_t(y) * size_t(wr) + size_t(x)];
          const float b = zl[size_t(y) * size_t(wr) + size_t(wr - 1 - x)];
          if (std::isfinite(a) || std::isfinite(b)) ++pixels;
          // Edge pixels may fall on either side of the mirrored edge (fill rule, snapping).
          if (std::isfinite(a) != std::isfinite(b) ||
              (std::isfinite(a) && std::fabs(a - b) > 0.05f))
            ++differ;
        }
      ++views;
    }
  }
  std::printf("  %zu views: %zu of %zu hand pixels differ from the mirrored right view\n", views,
              differ, pixels);
  EXPECT_EQ(views, 13u * 5u);
  EXPECT_LT(double(differ), 0.01 * double(pixels));
}

// --hand both: a per-pose choice that depends only on the pose's index (and the sampler's
// seed), recorded as `side`; about half left.
TEST(LeftHand, BothPicksASidePerPoseDeterministically) {
  TempDir dir;
  const std::string common = "generate --sample uniform --max-penetration 0 --count 200 --seed 3 "
                             "--hand both --mesh npy --maps none --quiet --out ";
  for (const char* run : {"a", "b"}) {
    const hs_test::CliRun r =
        hs_test::runCli(common + dir.file(run) + (run[0] == 'b' ? " --chunk 7 --threads 1" : ""));
    ASSERT_EQ(r.status, 0) << r.output;
  }
  const std::vector<nlohmann::json> a = hs_test::readManifestRecords(dir.file("a")),
                                    b = hs_test::readManifestRecords(dir.file("b"));
  ASSERT_EQ(a.size(), 200u);
  size_t lefts = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i]["side"], b[i]["side"]) << i;
    const bool left = a[i]["side"] == "left";
    lefts += left;
    EXPECT_EQ(a[i]["files"]["faces"], left ? "faces_left.npy" : "faces.npy");
  }
  EXPECT_GT(lefts, 70u);
  EXPECT_LT(lefts, 130u);
  EXPECT_EQ(hs_test::readBytes(dir.file("a/vertices.npy")),
            hs_test::readBytes(dir.file("b/vertices.npy")));
  const hs_test::CliRun cn =
      hs_test::runCli("generate --poses " + hs_test::dataFile("gestures.csv") +
                      " --hand left --controlnets --out " + dir.file("c"));
  EXPECT_EQ(cn.status, 1) << cn.output;
  EXPECT_NE(cn.output.find("--controlnets"), std::string::npos) << cn.output;
}

} // namespace
