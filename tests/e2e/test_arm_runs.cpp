// `generate --arm` (host/render/arm.h) through the program: the long arm changes only the
// forearm's pixels (and what it hides), leaves the frame of head-mounted views where the stub
// ends inside it, is the default with sampled cameras only, is recorded in dataset.json and
// run.json, and a profile without a forearm refuses it before anything is written.
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using hs_test::TempDir;

namespace {

struct Maps {
  int w = 0, h = 0;
  std::vector<float> z;
  std::vector<uint32_t> part;
};

Maps readMaps(const std::string& path) {
  Imf::InputFile file(path.c_str());
  const Imath::Box2i dw = file.header().dataWindow();
  Maps m;
  m.w = dw.max.x - dw.min.x + 1;
  m.h = dw.max.y - dw.min.y + 1;
  m.z.resize(size_t(m.w) * size_t(m.h));
  m.part.resize(m.z.size());
  Imf::FrameBuffer fb;
  fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(m.z.data()), sizeof(float),
                            sizeof(float) * size_t(m.w)));
  fb.insert("part", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(m.part.data()), sizeof(uint32_t),
                               sizeof(uint32_t) * size_t(m.w)));
  file.setFrameBuffer(fb);
  file.readPixels(dw.min.y, dw.max.y);
  return m;
}

nlohmann::json readJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

constexpr uint32_t kForearm = 17;

std::string sampled(const std::string& out, const std::string& extra) {
  return "generate --sample prior --count 12 --seed 4 --views 2 --camera-setup egocentric "
         "--mesh none --quiet --backend tbb --out " +
         out + " " + extra;
}

TEST(ArmRuns, LongArmChangesOnlyTheForearmAndLeavesTheFrame) {
  TempDir dir;
  const std::string longer = dir / "long", stub = dir / "stub";
  ASSERT_EQ(hs_test::runCli(sampled(longer, "")).status, 0); // auto: long with --views
  ASSERT_EQ(hs_test::runCli(sampled(stub, "--arm stub")).status, 0);
  size_t views = 0, long_leaves = 0, stub_inside = 0;
  for (const auto& entry : fs::directory_iterator(longer + "/maps")) {
    const std::string name = entry.path().filename().string();
    const Maps a = readMaps(entry.path().string()), b = readMaps(stub + "/maps/" + name);
    ASSERT_EQ(a.z.size(), b.z.size());
    ++views;
    // (a) What differs is the forearm's, in one map or the other (the arm, the dome it
    // replaces, or hand pixels the arm now hides).
    for (size_t p = 0; p < a.z.size(); ++p) {
      if (a.z[p] != b.z[p] || a.part[p] != b.part[p]) {
        ASSERT_TRUE(a.part[p] == kForearm || b.part[p] == kForearm) << name << " pixel " << p;
      }
    }
    // (b) The long arm reaches the image's border in every view that shows it.
    auto touches = [](const Maps& m, bool& shown) {
      shown = false;
      bool border = false;
      for (int j = 0; j < m.h; ++j)
        for (int i = 0; i < m.w; ++i)
          if (m.part[size_t(j) * size_t(m.w) + size_t(i)] == kForearm) {
            shown = true;
            border = border || i == 0 || j == 0 || i == m.w - 1 || j == m.h - 1;
          }
      return border;
    };
    bool shown_a = false, shown_b = false;
    const bool border_a = touches(a, shown_a), border_b = touches(b, shown_b);
    if (shown_a) {
      EXPECT_TRUE(border_a) << name;
      long_leaves += border_a;
    }
    stub_inside += shown_b && !border_b;
  }
  EXPECT_EQ(views, 24u);
  EXPECT_GT(long_leaves, 0u);
  // The stub ends inside the frame of some of these views (else the test shows nothing).
  EXPECT_GT(stub_inside, 0u);
  // Recorded: dataset.json and run.json say the arm is long; the stub run says nothing.
  const nlohmann::json ds = readJson(longer + "/dataset.json");
  ASSERT_TRUE(ds.contains("arm"));
  EXPECT_EQ(ds["arm"]["kind"], "long");
  EXPECT_EQ(ds["arm"]["length_mm"], 4000);
  EXPECT_EQ(readJson(longer + "/run.json")["arm"]["kind"], "long");
  EXPECT_FALSE(readJson(stub + "/dataset.json").contains("arm"));
  EXPECT_FALSE(readJson(stub + "/run.json").contains("arm"));
  // A resume must not mix arms: the long run's record refuses a stub continuation.
  const hs_test::CliRun again = hs_test::runCli(sampled(longer, "--arm stub --resume"));
  EXPECT_NE(again.status, 0) << again.output;
}

TEST(ArmRuns, PresetsKeepTheStubUnlessAsked) {
  TempDir dir;
  const std::string poses = "--poses " + hs_test::dataFile("gestures.csv") +
                            " --camera back --mesh none --quiet --backend tbb --out ";
  ASSERT_EQ(hs_test::runCli("generate " + poses + (dir / "auto")).status, 0);
  ASSERT_EQ(hs_test::runCli("generate " + poses + (dir / "stub") + " --arm stub").status, 0);
  ASSERT_EQ(hs_test::runCli("generate " + poses + (dir / "long") + " --arm long").status, 0);
  EXPECT_EQ(hs_test::treeDifference(dir / "auto/maps", dir / "stub/maps"), "");
  EXPECT_FALSE(readJson(dir / "auto/dataset.json").contains("arm"));
  EXPECT_EQ(readJson(dir / "long/dataset.json")["arm"]["kind"], "long");
}

TEST(ArmRuns, AProfileWithoutAForearmRefusesTheLongArm) {
  TempDir dir;
  const std::string out = dir / "out";
  const hs_test::CliRun r =
      hs_test::runCli("generate --poses " + hs_test::dataFile("gestures.csv") +
                      " --profile tubes --arm long --quiet --out " + out);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("no forearm"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out + "/manifest.jsonl"));
  // Auto is the stub there, with sampled cameras too.
  EXPECT_EQ(hs_test::runCli("generate --poses " + hs_test::dataFile("gestures.csv") +
                            " --profile tubes --views 1 --mesh none --quiet --out " + out)
                .status,
            0);
  EXPECT_FALSE(readJson(out + "/dataset.json").contains("arm"));
}

} // namespace
