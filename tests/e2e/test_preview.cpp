#include "host/io/exr_io.h"
#include "host/io/png.h"
#include "host/model/topology.h"
#include "host/render/background.h"
#include "host/render/preview.h"
#include "host/render/raster.h"
#include "host/util/error.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace {

using hs_test::readBytes;
using hs_test::TempDir;

namespace fs = std::filesystem;

using hs_test::errorOf;

using Rgb = std::array<int, 3>;

Rgb pixel(const hs::Rgb8Image& img, int x, int y) {
  const unsigned char* p = img.pixels.data() + (size_t(y) * size_t(img.width) + size_t(x)) * 3;
  return {p[0], p[1], p[2]};
}

int brightness(const Rgb& c) {
  return c[0] + c[1] + c[2];
}

// Ramp end points (host/preview.cpp): reversed viridis, near yellow, far purple.
constexpr Rgb kNearColour = {253, 231, 37};
constexpr Rgb kFarColour = {68, 1, 84};

constexpr int kW = 8, kH = 6;

// Left half (x < 4) background; right half a plane: depth 500 + 10 x + y + offset, normal
// facing the camera (0, 0, -1) in the top rows, tilted (0.6, 0, -0.8) in the bottom rows.
hs::RasterMaps planeMaps(float offset) {
  hs::RasterMaps maps;
  maps.width = kW;
  maps.height = kH;
  const size_t n = size_t(kW) * kH;
  maps.depth.assign(n, std::numeric_limits<float>::infinity());
  maps.normal.assign(3 * n, 0.0f);
  maps.part.assign(n, 0u);
  for (int y = 0; y < kH; ++y)
    for (int x = kW / 2; x < kW; ++x) {
      size_t i = size_t(y) * kW + size_t(x);
      maps.depth[i] = 500.0f + 10.0f * float(x) + float(y) + offset;
      std::array<float, 3> normal =
          y < kH / 2 ? std::array<float, 3>{0, 0, -1} : std::array<float, 3>{0.6f, 0, -0.8f};
      for (int k = 0; k < 3; ++k) maps.normal[3 * i + size_t(k)] = normal[size_t(k)];
      maps.part[i] = 3;
    }
  return maps;
}

bool isForeground(int x) {
  return x % kW >= kW / 2;
}

TEST(Preview, LayoutBackgroundShadingAndRamp) {
  hs::Rgb8Image img = hs::previewImage(planeMaps(0));
  ASSERT_EQ(img.width, 2 * kW);
  ASSERT_EQ(img.height, kH);
  ASSERT_EQ(img.pixels.size(), size_t(2 * kW * kH * 3));

  const Rgb bg = pixel(img, 0, 0);
  EXPECT_EQ(bg[0], bg[1]); // grey
  EXPECT_EQ(bg[1], bg[2]);
  EXPECT_LT(bg[0], 80); // dark
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < 2 * kW; ++x) {
      if (isForeground(x))
        EXPECT_NE(pixel(img, x, y), bg) << x << "," << y;
      else
        EXPECT_EQ(pixel(img, x, y), bg) << x << "," << y;
    }

  // Shaded half: facing the camera is brighter than tilted away; the same normal shades the
  // same whatever the depth.
  const Rgb facing = pixel(img, 5, 0), tilted = pixel(img, 5, kH - 1);
  EXPECT_GT(brightness(facing), brightness(tilted));
  EXPECT_EQ(pixel(img, 4, 0), pixel(img, 7, 2));
  EXPECT_EQ(pixel(img, 4, 3), pixel(img, 7, 5));
  // Full light on a white-ish tint: R and G of (n+1)/2 = 0.5 -> 0.75 * 255.
  EXPECT_EQ(facing[0], 191);
  EXPECT_EQ(facing[1], 191);

  // Depth half: the nearest pixel (x 4, y 0) is the ramp's near end, the farthest its far end,
  // and each step further is a different colour.
  EXPECT_EQ(pixel(img, kW + 4, 0), kNearColour);
  EXPECT_EQ(pixel(img, kW + 7, kH - 1), kFarColour);
  EXPECT_NE(pixel(img, kW + 5, 0), kNearColour);

  // Normalized to the foreground's own range: the same plane further away looks the same.
  hs::Rgb8Image far_img = hs::previewImage(planeMaps(1234.5f));
  EXPECT_EQ(far_img.pixels, img.pixels);
}

// A background surface (host/render/background.h) in the left half, nearer and farther than the
// hand: the ramp stays the hand's (the same depth half as without it), the surface takes the
// ramp's ends; the shaded half shades it like any surface.
TEST(Preview, TheRampIsTheHandsWithABackgroundSurface) {
  const hs::Rgb8Image plain = hs::previewImage(planeMaps(0));
  hs::RasterMaps maps = planeMaps(0);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW / 2; ++x) {
      const size_t i = size_t(y) * kW + size_t(x);
      maps.depth[i] = y < kH / 2 ? 100.0f : 2000.0f;
      maps.normal[3 * i + 2] = -1;
      maps.part[i] = hs::backgroundPartId();
    }
  const hs::Rgb8Image img = hs::previewImage(maps);
  for (int y = 0; y < kH; ++y) {
    for (int x = kW / 2; x < kW; ++x) EXPECT_EQ(pixel(img, kW + x, y), pixel(plain, kW + x, y));
    for (int x = 0; x < kW / 2; ++x)
      EXPECT_EQ(pixel(img, kW + x, y), y < kH / 2 ? kNearColour : kFarColour) << x << "," << y;
  }
}

TEST(Preview, TheRampTakesTheForearmWithinReachOfTheHand) {
  // The hand's plane spans 500 + 10 x + y mm (x in the right half). Forearm pixels more than
  // 250 mm beyond the hand's range (the long arm runs 4 m out of the frame) take the ramp's end
  // colours like a background surface, and the hand keeps its colours; forearm pixels within
  // 250 mm (the profile's forearm) widen the ramp, as the hand's own pixels would.
  const hs::Rgb8Image plain = hs::previewImage(planeMaps(0));
  auto withForearm = [](float near_mm, float far_mm) {
    hs::RasterMaps maps = planeMaps(0);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW / 2; ++x) {
        const size_t i = size_t(y) * kW + size_t(x);
        maps.depth[i] = y < kH / 2 ? near_mm : far_mm;
        maps.normal[3 * i + 2] = -1;
        maps.part[i] = hs::forearmPartId();
      }
    return hs::previewImage(maps);
  };
  const hs::Rgb8Image beyond = withForearm(100.0f, 4000.0f);
  for (int y = 0; y < kH; ++y) {
    for (int x = kW / 2; x < kW; ++x) EXPECT_EQ(pixel(beyond, kW + x, y), pixel(plain, kW + x, y));
    for (int x = 0; x < kW / 2; ++x)
      EXPECT_EQ(pixel(beyond, kW + x, y), y < kH / 2 ? kNearColour : kFarColour) << x << "," << y;
  }
  // Within reach: the ramp runs from the forearm's near pixels to its far ones, so the hand's
  // nearest pixel is no longer the near colour.
  const float hand_near = 500.0f + 10.0f * float(kW / 2),
              hand_far = 500.0f + 10.0f * float(kW - 1) + float(kH - 1);
  const hs::Rgb8Image within = withForearm(hand_near - 200.0f, hand_far + 200.0f);
  EXPECT_EQ(pixel(within, kW, 0), kNearColour);
  EXPECT_EQ(pixel(within, kW, kH - 1), kFarColour);
  EXPECT_NE(pixel(within, kW + kW / 2, 0), kNearColour);
  EXPECT_EQ(pixel(plain, kW + kW / 2, 0), kNearColour);
  EXPECT_EQ(hs::partNames()[hs::forearmPartId()], "forearm");
}

TEST(Preview, FlatDepthAndEmptyMaps) {
  hs::RasterMaps maps = planeMaps(0);
  for (float& d : maps.depth)
    if (std::isfinite(d)) d = 700.0f;
  hs::Rgb8Image img = hs::previewImage(maps);
  for (int y = 0; y < kH; ++y)
    for (int x = kW + kW / 2; x < 2 * kW; ++x) EXPECT_EQ(pixel(img, x, y), kNearColour);

  hs::RasterMaps empty = planeMaps(0);
  std::fill(empty.depth.begin(), empty.depth.end(), std::numeric_limits<float>::infinity());
  std::fill(empty.normal.begin(), empty.normal.end(), 0.0f);
  hs::Rgb8Image blank = hs::previewImage(empty);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < 2 * kW; ++x) EXPECT_EQ(pixel(blank, x, y), pixel(blank, 0, 0));
}

TEST(Preview, PngRoundTripIsExact) {
  TempDir dir;
  hs::Rgb8Image noise;
  noise.width = 17;
  noise.height = 5;
  noise.pixels.resize(17 * 5 * 3);
  for (size_t i = 0; i < noise.pixels.size(); ++i) noise.pixels[i] = (unsigned char)(i * 37 + 11);
  for (const hs::Rgb8Image& img : {hs::previewImage(planeMaps(0)), noise}) {
    std::string path = dir.file("p.png");
    hs::writePng(path, img);
    EXPECT_EQ(readBytes(path).substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    hs::Rgb8Image back = hs::readPng(path);
    EXPECT_EQ(back.width, img.width);
    EXPECT_EQ(back.height, img.height);
    EXPECT_EQ(back.pixels, img.pixels);
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"p.png"}); // no temporary left over
  }
}

TEST(Preview, ReadPngErrorsNameTheFile) {
  TempDir dir;
  std::string path = dir.file("bad.png");
  std::ofstream(path, std::ios::binary) << "not a png at all";
  std::string msg = errorOf([&] { hs::readPng(path); });
  EXPECT_NE(msg.find(path + ": not a PNG file"), std::string::npos) << msg;

  hs::writePng(path, hs::previewImage(planeMaps(0)));
  std::string bytes = readBytes(path);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 2);
  msg = errorOf([&] { hs::readPng(path); });
  EXPECT_NE(msg.find(path + ": bad PNG: "), std::string::npos) << msg;

  msg = errorOf([&] { hs::readPng(dir.file("missing.png")); });
  EXPECT_NE(msg.find(dir.file("missing.png") + ": cannot read"), std::string::npos) << msg;
}

// Image k filled with k-dependent values so misplacement shows.
hs::Rgb8Image tile(int k, int w, int h) {
  hs::Rgb8Image img;
  img.width = w;
  img.height = h;
  img.pixels.resize(size_t(w) * size_t(h) * 3);
  for (size_t i = 0; i < img.pixels.size(); ++i)
    img.pixels[i] = (unsigned char)(40 * (k + 1) + int(i % 37));
  return img;
}

TEST(Preview, ContactSheetPlacesImageKAtItsOffset) {
  const int w = 3, h = 2, count = 5;
  std::vector<hs::Rgb8Image> images;
  for (int k = 0; k < count; ++k) images.push_back(tile(k, w, h));
  for (int columns : {1, 2, 3, 5, 10}) {
    hs::Rgb8Image sheet = hs::contactSheet(images, columns);
    const int cols = std::min(columns, count), rows = (count + cols - 1) / cols;
    ASSERT_EQ(sheet.width, cols * w + (cols - 1) * 2) << columns;
    ASSERT_EQ(sheet.height, rows * h + (rows - 1) * 2) << columns;
    std::vector<bool> covered(size_t(sheet.width) * size_t(sheet.height), false);
    for (int k = 0; k < count; ++k) {
      const int x0 = (k % cols) * (w + 2), y0 = (k / cols) * (h + 2);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          EXPECT_EQ(pixel(sheet, x0 + x, y0 + y), pixel(images[size_t(k)], x, y))
              << "columns " << columns << " image " << k;
          covered[size_t(y0 + y) * size_t(sheet.width) + size_t(x0 + x)] = true;
        }
    }
    // Gutters and empty cells are black.
    for (int y = 0; y < sheet.height; ++y)
      for (int x = 0; x < sheet.width; ++x)
        if (!covered[size_t(y) * size_t(sheet.width) + size_t(x)]) {
          EXPECT_EQ(pixel(sheet, x, y), (Rgb{0, 0, 0})) << x << "," << y;
        }
  }
  EXPECT_EQ(hs::contactSheet({}, 4).pixels.size(), 0u);
  std::string msg = errorOf([&] { hs::contactSheet(images, 0); });
  EXPECT_NE(msg.find("columns"), std::string::npos) << msg;
}

TEST(Preview, WritePngFailureNamesPathAndLeavesNoTemporary) {
  TempDir dir;
  const hs::Rgb8Image img = hs::previewImage(planeMaps(0));
  std::string missing = dir.file("no/such/dir/out.png");
  std::string msg = errorOf([&] { hs::writePng(missing, img); });
  EXPECT_NE(msg.find(missing), std::string::npos) << msg;
  EXPECT_TRUE(dir.entries().empty());

  // The target is a directory: the temporary is written, the rename fails, and it is removed.
  fs::create_directory(dir.file("taken.png"));
  fs::create_directory(dir.file("taken.png/sub"));
  msg = errorOf([&] { hs::writePng(dir.file("taken.png"), img); });
  EXPECT_NE(msg.find(dir.file("taken.png")), std::string::npos) << msg;
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"taken.png"});

  // A zero-sized image is libpng's error, named by file.
  msg = errorOf([&] { hs::writePng(dir.file("empty.png"), hs::Rgb8Image{}); });
  EXPECT_NE(msg.find(dir.file("empty.png") + ": cannot write PNG: "), std::string::npos) << msg;
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"taken.png"});
}

// Keypoints over a preview: bones white, visible keypoints filled red, occluded hollow cyan
// rings of radius 3 (pixel centres within 3 px; a ring only those more than 2 px away), the
// same on both halves, clipped to each half, nothing for a keypoint behind the camera.
TEST(Preview, KeypointsDrawnOnBothHalves) {
  constexpr Rgb kGrey = {40, 40, 40}, kWhite = {255, 255, 255}, kRed = {255, 48, 48},
                kCyan = {64, 224, 255};
  const int w = 40, h = 30;
  hs::Rgb8Image img;
  img.width = 2 * w;
  img.height = h;
  img.pixels.assign(size_t(img.width) * size_t(h) * 3, 40);
  hs::ViewKeypoints k{};
  k.in_front.fill(false);
  k.visible.fill(false);
  auto set = [&](size_t j, double u, double v, bool visible) {
    k.pixel[j] = {u, v};
    k.in_front[j] = true;
    k.visible[j] = visible;
  };
  set(0, 10.5, 10.5, true);  // the wrist, visible
  set(1, 30.5, 10.5, false); // the thumb's base, occluded: bone 0-1 along row 10
  set(2, 1e9, -1e9, true);   // far outside: its bone from 1 clipped away
  set(5, 20.5, 25.5, true);  // index base; bone 0-5 to it
  k.pixel[6] = {5.5, 5.5};   // index PIP behind the camera (in_front false): nothing drawn
  set(20, 39.5, 5.5, true);  // the little tip at the right edge (its bone's other end hidden)
  hs::drawKeypoints(img, k);
  for (int half = 0; half < 2; ++half) {
    SCOPED_TRACE(half);
    const int o = half * w;
    EXPECT_EQ(pixel(img, o + 10, 10), kRed);
    EXPECT_EQ(pixel(img, o + 10, 13), kRed);   // 3 px below the centre
    EXPECT_EQ(pixel(img, o + 10, 14), kGrey);  // 4 px
    EXPECT_EQ(pixel(img, o + 20, 10), kWhite); // the bone 0-1
    EXPECT_EQ(pixel(img, o + 33, 10), kCyan);  // the ring, 3 px right of the centre
    EXPECT_EQ(pixel(img, o + 30, 13), kCyan);
    EXPECT_EQ(pixel(img, o + 30, 12), kGrey); // inside the ring: hollow
    EXPECT_EQ(pixel(img, o + 20, 25), kRed);
    EXPECT_EQ(pixel(img, o + 15, 17), kWhite); // halfway along 0-5: (15.5, 18) -> row 17 or 18
    EXPECT_EQ(pixel(img, o + 5, 5), kGrey);    // behind the camera
    EXPECT_EQ(pixel(img, o + 39, 5), kRed);
  }
  EXPECT_EQ(pixel(img, w + 1, 5), kGrey); // the left half's dot at its edge does not spill
  EXPECT_EQ(pixel(img, w + 0, 5), kGrey);
}

// generate --preview-keypoints: a preview of every view with its keypoints drawn, named in the
// view's record (preview_keypoints); equal to previewImage of the view's maps (FLOAT normals
// read back) with drawKeypoints of the manifest's keypoints; the first view's plain preview and
// the contact sheet keep their bytes.
TEST(Preview, KeypointPreviewsOfEveryView) {
  TempDir dir;
  const std::string args = "generate --poses " + hs_test::dataFile("gestures.csv") +
                           " --views 2 --camera-seed 2 --float-normals --mesh none --size 64x48 "
                           "--preview --quiet --out ";
  ASSERT_EQ(hs_test::runCli(args + dir.file("plain")).status, 0);
  const hs_test::CliRun r = hs_test::runCli(args + dir.file("kp") + " --preview-keypoints");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::vector<nlohmann::json> records = hs_test::readManifestRecords(dir.file("kp"));
  ASSERT_EQ(records.size(), 13u);
  size_t hidden = 0, shown = 0;
  for (const nlohmann::json& rec : records) {
    const std::string first = rec["files"]["preview"];
    EXPECT_EQ(readBytes(dir.file("kp/") + first), readBytes(dir.file("plain/") + first));
    ASSERT_EQ(rec["views"].size(), 2u);
    for (const nlohmann::json& view : rec["views"]) {
      const std::string name = view["preview_keypoints"];
      char expected_name[96];
      std::snprintf(expected_name, sizeof expected_name, "previews/%06zu_%s_keypoints.png",
                    rec["index"].get<size_t>(), view["camera"]["name"].get<std::string>().c_str());
      EXPECT_EQ(name, expected_name);
      const hs::ExrImage exr = hs::readExr(dir.file("kp/") + view["file"].get<std::string>());
      hs::RasterMaps maps;
      maps.width = exr.width;
      maps.height = exr.height;
      const size_t pixels = size_t(exr.width) * size_t(exr.height);
      maps.normal.resize(3 * pixels);
      for (const hs::ExrChannel& c : exr.channels) {
        if (c.name == "Z") maps.depth = c.floats;
        if (c.name == "part") maps.part = c.uints;
        for (size_t a = 0; a < 3; ++a)
          if (c.name == std::string("N.") + "XYZ"[a])
            for (size_t p = 0; p < pixels; ++p) maps.normal[3 * p + a] = c.floats[p];
      }
      hs::ViewKeypoints k{};
      for (size_t j = 0; j < 21; ++j) {
        const nlohmann::json& p = view["keypoints_2d"][j];
        k.in_front[j] = !p.is_null();
        if (!p.is_null()) k.pixel[j] = {p[0].get<double>(), p[1].get<double>()};
        k.visible[j] = view["visible"][j].get<bool>();
        hidden += !k.visible[j];
        shown += k.visible[j];
      }
      hs::Rgb8Image want = hs::previewImage(maps);
      hs::drawKeypoints(want, k);
      const hs::Rgb8Image got = hs::readPng(dir.file("kp/") + name);
      ASSERT_EQ(got.width, want.width);
      ASSERT_EQ(got.height, want.height);
      EXPECT_TRUE(got.pixels == want.pixels) << name;
    }
  }
  EXPECT_GT(hidden, 0u);
  EXPECT_GT(shown, 0u);
  EXPECT_EQ(readBytes(dir.file("kp/previews/contact_sheet.png")),
            readBytes(dir.file("plain/previews/contact_sheet.png")));
}

} // namespace
