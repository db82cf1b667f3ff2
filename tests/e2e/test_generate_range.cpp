// runGenerate over a row range of the pose file (first > 0): what a shard will run. Global
// indices name the files and the manifest records, batch rows count from the range's start,
// and the contact sheet shows the range's first poses.
#include "host/io/png.h"
#include "host/job/generate.h"
#include "host/util/npy.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

using hs_test::TempDir;

TEST(GenerateRange, GlobalIndicesBatchRowsAndContactSheet) {
  TempDir tmp;
  hs::RunSpec opt;
  opt.poses_path = hs_test::dataFile("poses.csv");
  opt.out_dir = tmp / "out";
  opt.rows.first = 14; // past the 16 poses a sheet shows: global indices would miss most
  opt.rows.count = 6;
  opt.tess = 3;
  opt.view.width = 32;
  opt.view.height = 24;
  opt.chunk = 4;
  opt.backend = hs::Backend::kSerial;
  opt.outputs.mesh = hs::MeshFormat::kNpy;
  opt.outputs.preview = true;
  opt.quiet = true;
  const hs::GenerateReport report = hs::runGenerate(opt, nullptr);
  EXPECT_EQ(report.poses, 6u);

  std::ifstream in(tmp / "out/manifest.jsonl");
  std::vector<nlohmann::json> records;
  for (std::string line; std::getline(in, line);) records.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(records.size(), 6u);
  for (size_t k = 0; k < records.size(); ++k) {
    EXPECT_EQ(records[k]["index"], 14 + k);
    EXPECT_EQ(records[k]["npy_row"], k);
    char name[64];
    std::snprintf(name, sizeof name, "previews/%06zu.png", 14 + k);
    EXPECT_EQ(records[k]["files"]["preview"], name);
    EXPECT_TRUE(std::filesystem::exists(tmp / ("out/" + std::string(name)))) << name;
  }
  const hs::NpyArray vertices = hs::readNpy(tmp / "out/vertices.npy");
  ASSERT_EQ(vertices.shape.size(), 3u);
  EXPECT_EQ(vertices.shape[0], 6u);
  // Six previews (2 W x H each) on a sheet 4 wide: two rows, 2-pixel gutters.
  const hs::Rgb8Image sheet = hs::readPng(tmp / "out/previews/contact_sheet.png");
  EXPECT_EQ(sheet.width, 4 * (2 * opt.view.width + 2) - 2);
  EXPECT_EQ(sheet.height, 2 * (opt.view.height + 2) - 2);
}

} // namespace
