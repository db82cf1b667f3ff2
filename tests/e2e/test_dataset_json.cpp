// The run record's annotation contract (dataset.json, written by every generate run): joint
// order and names, part ids, the camera and depth conventions, what made the poses; and
// --joint-order's permutations of the keypoints, by name, in the manifest and the record.
#include "host/model/topology.h"
#include "host/render/keypoints.h"
#include "host/util/error.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <set>
#include <sstream>
#include <string>

namespace {

using hs_test::TempDir;

// dataset.json states the conventions in the file: joint order and names, part ids, the camera
// and depth conventions, the PNG scale (0 when no PNG depth was written), what made the poses.
TEST(Dataset, RecordStatesTheAnnotationContract) {
  TempDir dir;
  for (const char* maps : {"exr", "png16"}) {
    const std::string out = dir.file(maps);
    const std::string poses = hs_test::dataFile("gestures.csv");
    const hs_test::CliRun r = hs_test::runCli("generate --poses " + poses + " --maps " + maps +
                                              " --mesh none --quiet --out " + out);
    ASSERT_EQ(r.status, 0) << r.output;
    const nlohmann::json rec = nlohmann::json::parse(hs_test::readBytes(out + "/dataset.json"));
    EXPECT_EQ(rec["program"], "handsynth");
    EXPECT_EQ(rec["profile"], "default");
    EXPECT_EQ(rec["poses"], poses);
    EXPECT_EQ(rec["tess"], 8);
    const nlohmann::json& c = rec["conventions"];
    EXPECT_EQ(c["joint_order"], "mediapipe21");
    ASSERT_EQ(c["joints"].size(), size_t(HS_NUM_JOINTS));
    for (int j = 0; j < HS_NUM_JOINTS; ++j)
      EXPECT_EQ(c["joints"][size_t(j)], hs::keypointNames()[size_t(j)]);
    EXPECT_EQ(c["joints"][0], "wrist");
    EXPECT_EQ(c["joints"][4], "thumb_tip");
    EXPECT_EQ(c["joints"][20], "little_tip");
    ASSERT_EQ(c["part_ids"].size(), hs::partNames().size());
    for (size_t p = 0; p < hs::partNames().size(); ++p)
      EXPECT_EQ(c["part_ids"][p], hs::partNames()[p]);
    EXPECT_NE(c["camera"].get<std::string>().find("OpenCV"), std::string::npos);
    EXPECT_NE(c["depth"].get<std::string>().find("z-depth"), std::string::npos);
    EXPECT_EQ(c["depth_png16_scale_mm"], std::string(maps) == "png16" ? 1.0 : 0.0);
  }
}

// --joint-order: the written keypoints in another data set's order (a permutation of the
// mediapipe21 ones, by name), stated in dataset.json.
TEST(Dataset, JointOrdersArePermutationsOfTheKeypointsByName) {
  std::set<std::string> names(hs::keypointNames().begin(), hs::keypointNames().end());
  ASSERT_EQ(names.size(), size_t(HS_NUM_JOINTS));
  for (const std::string& order : hs::jointOrderNames()) {
    std::set<int> seen(hs::jointOrder(order).begin(), hs::jointOrder(order).end());
    EXPECT_EQ(seen.size(), size_t(HS_NUM_JOINTS)) << order;
  }
  auto at = [](const char* order, int k) {
    return hs::keypointNames()[size_t(hs::jointOrder(order)[size_t(k)])];
  };
  // HO-3D: MANO's 16 joints (wrist; index, middle, pinky, ring, thumb from the base), then tips.
  EXPECT_STREQ(at("ho3d21", 0), "wrist");
  EXPECT_STREQ(at("ho3d21", 1), "index_mcp");
  EXPECT_STREQ(at("ho3d21", 7), "little_mcp");
  EXPECT_STREQ(at("ho3d21", 10), "ring_mcp");
  EXPECT_STREQ(at("ho3d21", 13), "thumb_cmc");
  EXPECT_STREQ(at("ho3d21", 16), "thumb_tip");
  EXPECT_STREQ(at("ho3d21", 20), "little_tip");
  // InterHand2.6M: each finger tip to base, thumb first, then the wrist.
  EXPECT_STREQ(at("interhand21", 0), "thumb_tip");
  EXPECT_STREQ(at("interhand21", 3), "thumb_cmc");
  EXPECT_STREQ(at("interhand21", 16), "little_tip");
  EXPECT_STREQ(at("interhand21", 20), "wrist");
  EXPECT_STREQ(at("rhd21", 0), "wrist");
  EXPECT_STREQ(at("rhd21", 1), "thumb_tip");
  EXPECT_STREQ(at("rhd21", 4), "thumb_cmc");
  EXPECT_STREQ(at("rhd21", 5), "index_tip");
  EXPECT_STREQ(at("rhd21", 8), "index_mcp");
  EXPECT_STREQ(at("rhd21", 17), "little_tip");
  EXPECT_STREQ(at("rhd21", 20), "little_mcp");
  EXPECT_THROW(hs::jointOrder("mano"), hs::Error);

  TempDir dir;
  const std::string poses = hs_test::dataFile("gestures.csv");
  for (const char* order : {"mediapipe21", "ho3d21"}) {
    const hs_test::CliRun r =
        hs_test::runCli("generate --poses " + poses + " --joint-order " + order +
                        " --mesh none --quiet --out " + dir.file(order));
    ASSERT_EQ(r.status, 0) << r.output;
  }
  std::istringstream a(hs_test::readBytes(dir.file("mediapipe21/manifest.jsonl"))),
      b(hs_test::readBytes(dir.file("ho3d21/manifest.jsonl")));
  const hs::JointOrder& o = hs::jointOrder("ho3d21");
  for (std::string la, lb; std::getline(a, la) && std::getline(b, lb);) {
    const nlohmann::json ra = nlohmann::json::parse(la), rb = nlohmann::json::parse(lb);
    for (int k = 0; k < HS_NUM_JOINTS; ++k) {
      EXPECT_EQ(rb["keypoints_hand"][size_t(k)], ra["keypoints_hand"][size_t(o[size_t(k)])]);
      EXPECT_EQ(rb["views"][0]["keypoints_2d"][size_t(k)],
                ra["views"][0]["keypoints_2d"][size_t(o[size_t(k)])]);
      EXPECT_EQ(rb["views"][0]["visible"][size_t(k)],
                ra["views"][0]["visible"][size_t(o[size_t(k)])]);
    }
  }
  const nlohmann::json rec =
      nlohmann::json::parse(hs_test::readBytes(dir.file("ho3d21/dataset.json")));
  EXPECT_EQ(rec["conventions"]["joint_order"], "ho3d21");
  EXPECT_EQ(rec["conventions"]["joints"][13], "thumb_cmc");
}

} // namespace
