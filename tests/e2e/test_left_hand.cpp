// Left hands (`generate --hand left|both`): a left hand is the right hand mirrored in
// hand-space x. Checked against the right hand's own outputs reflected here: PLY vertices and
// normals, faces wound the other way (so the mesh is still closed and outward), part ids,
// keypoints, penetration; and the maps: each view is the mirror image of the right hand's.
#include "host/io/exr_io.h"
#include "host/io/mesh_io.h"
#include "host/model/topology.h"
#include "tests/exr_test_support.h"
#include "tests/hand_geometry_support.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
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

// Every view of a left hand is the right hand's view mirrored, pixel for pixel and bit for bit:
// depth and part at (W-1-x, y) equal the right's at (x, y), normals with their camera x
// negated, the camera mirrored (hs::mirroredCamera); over sampled views (principal points off
// the image centre) and the presets.
TEST(LeftHand, EveryViewIsTheRightViewMirroredExactly) {
  TempDir dir;
  const struct {
    const char* name;
    std::string args;
    size_t views;
  } cases[] = {
      {"sampled", "--sample prior --count 24 --seed 11 --views 3 --camera-seed 4 --size 96x80", 3},
      {"presets", "--poses " + hs_test::dataFile("gestures.csv") + " --camera all --size 80x64",
       5}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    for (const char* hand : {"right", "left"}) {
      const hs_test::CliRun r =
          hs_test::runCli("generate " + c.args + " --hand " + hand + " --mesh none --quiet --out " +
                          dir.file(std::string(c.name) + "_" + hand));
      ASSERT_EQ(r.status, 0) << r.output;
    }
    const std::vector<nlohmann::json> right = hs_test::readManifestRecords(
                                          dir.file(std::string(c.name) + "_right")),
                                      left = hs_test::readManifestRecords(
                                          dir.file(std::string(c.name) + "_left"));
    ASSERT_EQ(left.size(), right.size());
    ASSERT_GE(right.size(), 13u);
    size_t views = 0, pixels = 0, differ = 0;
    for (size_t i = 0; i < right.size(); ++i) {
      ASSERT_EQ(left[i]["dofs"], right[i]["dofs"]) << i;
      ASSERT_EQ(right[i]["views"].size(), c.views);
      for (size_t v = 0; v < c.views; ++v) {
        const nlohmann::json &vr = right[i]["views"][v], &vl = left[i]["views"][v];
        const hs::ExrImage a =
            hs::readExr(dir.file(std::string(c.name) + "_right/") + vr["file"].get<std::string>());
        const hs::ExrImage b =
            hs::readExr(dir.file(std::string(c.name) + "_left/") + vl["file"].get<std::string>());
        ASSERT_EQ(a.width, b.width);
        ASSERT_EQ(a.height, b.height);
        ASSERT_EQ(a.channels.size(), 5u);
        ASSERT_EQ(b.channels.size(), 5u);
        // Channels in the file's order: N.X N.Y N.Z Z part.
        const std::vector<float>& za = a.channels[3].floats;
        const std::vector<float>& zb = b.channels[3].floats;
        ASSERT_EQ(a.channels[3].name, "Z");
        ASSERT_EQ(a.channels[0].name, "N.X");
        const size_t w = size_t(a.width);
        for (size_t y = 0; y < size_t(a.height); ++y)
          for (size_t x = 0; x < w; ++x) {
            const size_t p = y * w + x, q = y * w + (w - 1 - x);
            if (std::isfinite(za[p]) || std::isfinite(zb[q])) ++pixels;
            bool same = std::memcmp(&za[p], &zb[q], sizeof(float)) == 0 &&
                        a.channels[4].uints[p] == b.channels[4].uints[q];
            // Half bits: x negated (the sign bit flipped, a zero stays +0), y and z equal.
            const uint16_t nxa = a.channels[0].halves[p], nxb = b.channels[0].halves[q];
            same = same && ((nxa & 0x7fff) == 0 ? (nxb & 0x7fff) == 0 : nxb == (nxa ^ 0x8000));
            for (size_t k = 1; k < 3; ++k)
              same = same && a.channels[k].halves[p] == b.channels[k].halves[q];
            differ += !same;
          }
        // The camera: the right one mirrored.
        const nlohmann::json &ca = vr["camera"], &cb = vl["camera"];
        EXPECT_EQ(cb["cx"].get<double>(), ca["width"].get<double>() - ca["cx"].get<double>());
        for (size_t k = 0; k < 16; ++k) {
          const size_t row = k / 4, col = k % 4;
          const double sign = (row == 0) != (col == 0) ? -1.0 : 1.0;
          EXPECT_EQ(cb["camera_from_hand"][k].get<double>(),
                    sign * ca["camera_from_hand"][k].get<double>());
        }
        ++views;
      }
    }
    std::printf("  %s: %zu views, %zu of %zu hand pixels differ from the mirrored right view\n",
                c.name, views, differ, pixels);
    EXPECT_GT(pixels, views * 100);
    EXPECT_EQ(differ, 0u);
  }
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
