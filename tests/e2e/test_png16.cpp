// 16-bit PNG depth (`--maps png16`, host/sinks/png16_sink.cpp): the value rule in
// closed form, the PNG's bytes against the PNG specification (big-endian samples, read with
// zlib, not libpng), and the maps of a real run against the EXR depth of the same views.
#include "host/io/png.h"
#include "host/model/topology.h"
#include "host/render/keypoints.h"
#include "host/sinks/sinks.h"
#include "tests/exr_test_support.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

using hs_test::TempDir;

TEST(Png16, DepthUnitsRoundToMillimetresWithZeroForNoMeasurement) {
  EXPECT_EQ(hs::kPng16DepthScaleMm, 1.0);
  EXPECT_EQ(hs::depthUnits(std::numeric_limits<float>::infinity()), 0); // background
  EXPECT_EQ(hs::depthUnits(std::nanf("")), 0);
  EXPECT_EQ(hs::depthUnits(-3.0f), 0);
  EXPECT_EQ(hs::depthUnits(0.2f), 1); // a real depth is never 0
  EXPECT_EQ(hs::depthUnits(449.49f), 449);
  EXPECT_EQ(hs::depthUnits(449.51f), 450);
  EXPECT_EQ(hs::depthUnits(65535.4f), 65535);
  EXPECT_EQ(hs::depthUnits(65536.0f), 0); // beyond the range: no measurement
}

// The IDAT of a 2 x 1 image decompressed by zlib: filter byte 0, then big-endian samples.
TEST(Png16, SamplesAreBigEndianAsThePngSpecificationSays) {
  TempDir dir;
  hs::Gray16Image img;
  img.width = 2;
  img.height = 1;
  img.pixels = {0x1234, 0xfffe};
  hs::writePng16(dir.file("a.png"), img);
  const std::string bytes = hs_test::readBytes(dir.file("a.png"));
  ASSERT_EQ(bytes.compare(0, 8, "\x89PNG\r\n\x1a\n"), 0);
  // IHDR: width, height, bit depth 16, colour type 0 (grey).
  ASSERT_EQ(bytes.compare(12, 4, "IHDR"), 0);
  EXPECT_EQ(uint8_t(bytes[24]), 16);
  EXPECT_EQ(uint8_t(bytes[25]), 0);
  std::string idat;
  for (size_t pos = 8; pos + 12 <= bytes.size();) {
    const uint32_t len =
        (uint32_t(uint8_t(bytes[pos])) << 24) | (uint32_t(uint8_t(bytes[pos + 1])) << 16) |
        (uint32_t(uint8_t(bytes[pos + 2])) << 8) | uint32_t(uint8_t(bytes[pos + 3]));
    if (bytes.compare(pos + 4, 4, "IDAT") == 0) idat += bytes.substr(pos + 8, len);
    pos += 12 + len;
  }
  unsigned char raw[16];
  uLongf raw_len = sizeof raw;
  ASSERT_EQ(uncompress(raw, &raw_len, reinterpret_cast<const Bytef*>(idat.data()), idat.size()),
            Z_OK);
  ASSERT_EQ(raw_len, 5u);
  // Undo the row's filter (PNG section 9; one row: the row above is zeros, so Up is None and
  // Paeth is Sub), 2 bytes per pixel.
  unsigned char x[4];
  for (int i = 0; i < 4; ++i) {
    const int left = i >= 2 ? x[i - 2] : 0;
    const int filter = raw[0];
    ASSERT_LE(filter, 4);
    const int pred = filter == 1 || filter == 4 ? left : filter == 3 ? left / 2 : 0;
    x[i] = uint8_t(raw[1 + i] + pred);
  }
  EXPECT_EQ(x[0], 0x12);
  EXPECT_EQ(x[1], 0x34);
  EXPECT_EQ(x[2], 0xff);
  EXPECT_EQ(x[3], 0xfe);
  const hs::Gray16Image back = hs::readPng16(dir.file("a.png"));
  EXPECT_EQ(back.pixels, img.pixels);
  EXPECT_THROW(hs::readPng16(dir.file("missing.png")), hs::Error);
}

using hs_test::readZ;

// Every view of the 13 gestures from all five presets: the PNG's depth is the EXR's Z to
// within half a millimetre (rounding), background exactly where the EXR has none, and the
// manifest names the file and the scale.
TEST(Png16, DepthRoundTripsToTheExrDepthWithinHalfAMillimetre) {
  TempDir dir;
  const std::string out = dir.file("out");
  const hs_test::CliRun r = hs_test::runCli(
      "generate --poses " + hs_test::dataFile("gestures.csv") +
      " --maps exr,png16 --camera all --size 96x80 --mesh none --quiet --out " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream manifest(hs_test::readBytes(out + "/manifest.jsonl"));
  size_t views = 0, covered = 0;
  double worst = 0;
  for (std::string line; std::getline(manifest, line);) {
    const nlohmann::json rec = nlohmann::json::parse(line);
    EXPECT_EQ(rec["depth_png16_scale_mm"], 1.0);
    for (const auto& view : rec["views"]) {
      int w = 0, h = 0;
      const std::vector<float> z = readZ(out + "/" + view["file"].get<std::string>(), w, h);
      const hs::Gray16Image png = hs::readPng16(out + "/" + view["depth_png16"].get<std::string>());
      ASSERT_EQ(png.width, w);
      ASSERT_EQ(png.height, h);
      for (size_t p = 0; p < z.size(); ++p) {
        if (!std::isfinite(z[p])) {
          ASSERT_EQ(png.pixels[p], 0) << view["depth_png16"] << " pixel " << p;
          continue;
        }
        ASSERT_NE(png.pixels[p], 0) << view["depth_png16"] << " pixel " << p;
        worst = std::max(worst, std::fabs(double(png.pixels[p]) - double(z[p])));
        ++covered;
      }
      ++views;
    }
  }
  std::printf("  %zu views, %zu hand pixels: PNG depth within %.3f mm of the EXR's\n", views,
              covered, worst);
  EXPECT_EQ(views, 13u * 5u);
  EXPECT_GT(covered, 13u * 5u * 100u);
  EXPECT_LE(worst, 0.5 + 1e-3);
}

} // namespace
