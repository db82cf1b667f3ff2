// Hand profiles: the bundled ones load with the documented values; malformed profiles give an
// error naming the file and the key.
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/poses/pose_io.h"
#include "host/util/error.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace {

std::string bundledText(const char* name) {
  std::ifstream in(std::string(HANDSYNTH_SOURCE_DIR) + "/data/profiles/" + name + ".json");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string errorOf(const std::string& text) {
  try {
    hs::parseProfile(text, "custom.json");
  } catch (const hs::Error& e) {
    return e.what();
  }
  return "";
}

TEST(Profile, BundledProfilesLoad) {
  hs::HandProfile paper = hs::loadProfile("paper");
  EXPECT_EQ(paper.name, "paper");
  // MODEL section 4: half-sizes L/3 for the movable bones.
  for (int c = 0; c < HS_NUM_CHAINS; ++c)
    for (int b = 1; b < 4; ++b) {
      EXPECT_FLOAT_EQ(paper.rig.half_width[c][b], paper.rig.length[c][b - 1] / 3.0f);
      EXPECT_FLOAT_EQ(paper.rig.half_height[c][b], paper.rig.length[c][b - 1] / 3.0f);
      for (int i = 0; i < 4; ++i) EXPECT_EQ(paper.rig.section_weight[c][i], 1.0f);
    }
  hs::HandProfile def = hs::loadProfile("default");
  EXPECT_EQ(def.name, "default");
  // The rest frames are orthonormal and right-handed: e = d x n.
  for (int c = 0; c < HS_NUM_CHAINS; ++c) {
    const float* e = def.rig.rest_e[c];
    const float* n = def.rig.rest_n[c];
    const float* d = def.rig.rest_d[c];
    EXPECT_NEAR(d[1] * n[2] - d[2] * n[1], e[0], 1e-6);
    EXPECT_NEAR(d[2] * n[0] - d[0] * n[2], e[1], 1e-6);
    EXPECT_NEAR(d[0] * n[1] - d[1] * n[0], e[2], 1e-6);
    EXPECT_NEAR(e[0] * n[0] + e[1] * n[1] + e[2] * n[2], 0.0, 1e-6);
  }
}

TEST(Profile, MalformedProfilesNameFileAndKey) {
  nlohmann::json good = nlohmann::json::parse(bundledText("default"));
  EXPECT_EQ(errorOf(good.dump()), "");

  EXPECT_NE(errorOf("{ not json").find("custom.json: not valid JSON"), std::string::npos);

  auto withChange = [&](auto change) {
    nlohmann::json j = good;
    change(j);
    return errorOf(j.dump());
  };
  std::string e = withChange([](nlohmann::json& j) { j["chains"]["index"].erase("lengths"); });
  EXPECT_NE(e.find("custom.json: chains.index.lengths: missing"), std::string::npos) << e;
  e = withChange([](nlohmann::json& j) { j["chains"]["ring"]["half_width"][2] = -1; });
  EXPECT_NE(e.find("chains.ring.half_width[2]: must be in (0, 1000]"), std::string::npos) << e;
  e = withChange([](nlohmann::json& j) { j["chains"]["pinky"] = j["chains"]["little"]; });
  EXPECT_NE(e.find("chains.pinky: unknown chain"), std::string::npos) << e;
  e = withChange([](nlohmann::json& j) { j["limits"]["index_mcp_twist"] = {0, 1}; });
  EXPECT_NE(e.find("limits.index_mcp_twist: unknown DOF"), std::string::npos) << e;
  e = withChange([](nlohmann::json& j) { j["limits"].erase("tz"); });
  EXPECT_NE(e.find("limits.tz: missing"), std::string::npos) << e;
  e = withChange([](nlohmann::json& j) { j["limits"]["ring_pip_flex"] = {10, -10}; });
  EXPECT_NE(e.find("limits.ring_pip_flex: lower limit above upper limit"), std::string::npos) << e;
  e = withChange([](nlohmann::json& j) { j["rest"] = {{"ring_pip_flex", 500}}; });
  EXPECT_NE(e.find("rest.ring_pip_flex: outside the limits"), std::string::npos) << e;
  e = withChange(
      [](nlohmann::json& j) { j["chains"]["thumb"]["root"] = j["chains"]["thumb"]["base"]; });
  EXPECT_NE(e.find("chains.thumb.root: must differ from base"), std::string::npos) << e;
  e = withChange([](nlohmann::json& j) { j["chains"]["middle"]["tip_cap"] = "big"; });
  EXPECT_NE(e.find("chains.middle.tip_cap: expected a number"), std::string::npos) << e;
}

// "coupled_limits": the upper limit of a DOF piecewise linear in another's value, constant
// beyond the ends; malformed entries name the file and the key.
TEST(Profile, CoupledLimits) {
  const hs::HandProfile def = hs::loadProfile("default");
  const int pip = hs::findDof("little_pip_flex"), dip = hs::findDof("little_dip_flex");
  const hs::CoupledLimit* c = hs::coupledLimitOf(def, dip);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->by, pip);
  EXPECT_EQ(hs::coupledLimitOf(def, pip), nullptr);
  // Constant before the first point and after the last, linear between.
  const auto [x0, y0] = c->points.front();
  const auto [x1, y1] = c->points.back();
  EXPECT_EQ(c->upperAt(x0 - 50), y0);
  EXPECT_EQ(c->upperAt(x0), y0);
  EXPECT_EQ(c->upperAt(x1 + 50), y1);
  EXPECT_NEAR(c->upperAt(0.5f * (x0 + x1)), 0.5 * (y0 + y1), 1e-4);
  float pose[hs::kNumDofs] = {};
  pose[pip] = x1;
  EXPECT_EQ(hs::limitInPose(def, dip, pose).hi, std::min(y1, def.limits[dip].hi));
  EXPECT_EQ(hs::limitInPose(def, dip, pose).lo, def.limits[dip].lo);
  EXPECT_EQ(hs::limitInPose(def, pip, pose).hi, def.limits[pip].hi); // not coupled
  pose[pip] = def.limits[pip].lo;
  EXPECT_EQ(hs::limitInPose(def, dip, pose).hi, def.limits[dip].hi); // the coupling not biting

  nlohmann::json good = nlohmann::json::parse(bundledText("default"));
  auto withCoupled = [&](const nlohmann::json& list) {
    nlohmann::json j = good;
    j["coupled_limits"] = list;
    return errorOf(j.dump());
  };
  const nlohmann::json ok = {{"dof", "index_dip_flex"},
                             {"by", "index_pip_flex"},
                             {"upper", nlohmann::json::parse("[[80, 90], [110, 60]]")}};
  EXPECT_EQ(withCoupled(nlohmann::json::array({ok})), "");
  auto changed = [&](const char* key, const nlohmann::json& v) {
    nlohmann::json item = ok;
    item[key] = v;
    return withCoupled(nlohmann::json::array({item}));
  };
  std::string e = withCoupled(3);
  EXPECT_NE(e.find("custom.json: coupled_limits: expected an array"), std::string::npos) << e;
  e = changed("dof", "index_dip_twist");
  EXPECT_NE(e.find("coupled_limits[0].dof: unknown DOF \"index_dip_twist\""), std::string::npos)
      << e;
  e = changed("by", "index_dip_flex");
  EXPECT_NE(e.find("coupled_limits[0].by: must differ from dof"), std::string::npos) << e;
  e = changed("upper", nlohmann::json::array());
  EXPECT_NE(e.find("coupled_limits[0].upper: expected an array of [by, upper] pairs"),
            std::string::npos)
      << e;
  e = changed("upper", nlohmann::json::parse("[[110, 60], [80, 90]]"));
  EXPECT_NE(e.find("coupled_limits[0].upper[1]: by values must ascend strictly"), std::string::npos)
      << e;
  e = changed("upper", nlohmann::json::parse("[[80, 90], [110, -20]]"));
  EXPECT_NE(e.find("coupled_limits[0].upper[1]: upper limit below the lower limit of "
                   "index_dip_flex"),
            std::string::npos)
      << e;
  e = changed("upper", nlohmann::json::parse("[[80, 90, 1]]"));
  EXPECT_NE(e.find("coupled_limits[0].upper[0]: expected an array of 2 numbers"), std::string::npos)
      << e;
  e = changed("lower", 1);
  EXPECT_NE(e.find("coupled_limits[0].lower: unknown key"), std::string::npos) << e;
  e = withCoupled(nlohmann::json::array({ok, ok}));
  EXPECT_NE(e.find("coupled_limits[1].dof: index_dip_flex is coupled twice"), std::string::npos)
      << e;
  nlohmann::json chained = ok;
  chained["dof"] = "index_pip_flex";
  chained["by"] = "index_mcp_flex";
  e = withCoupled(nlohmann::json::array({ok, chained}));
  EXPECT_NE(e.find("coupled_limits[0].by: index_pip_flex is itself coupled"), std::string::npos)
      << e;
  nlohmann::json j = good;
  j["coupled_limits"] = nlohmann::json::array({ok});
  j["rest"] = {{"index_pip_flex", 110}, {"index_dip_flex", 80}};
  e = errorOf(j.dump());
  EXPECT_NE(e.find("coupled_limits[0]: the rest value of index_dip_flex is above its coupled "
                   "limit"),
            std::string::npos)
      << e;
}

TEST(Profile, UnknownNameListsBundled) {
  try {
    hs::loadProfile("gorilla");
    FAIL() << "expected an error";
  } catch (const hs::Error& e) {
    std::string msg = e.what();
    EXPECT_NE(msg.find("unknown profile 'gorilla'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("default, paper"), std::string::npos) << msg;
  }
}

} // namespace

namespace {

// The default profile's thumb meets the index fingertip in the pinch and OK gestures (tip
// joints about two cap lengths apart, i.e. skin contact) and is well away from it in the open
// hand. Gestures from data/gestures.csv.
TEST(Profile, DefaultThumbOpposesIndexInPinchAndOk) {
  hs::HandProfile prof = hs::loadProfile("default");
  hs::PoseBatch g = hs::readPoses(std::string(HANDSYNTH_SOURCE_DIR) + "/data/gestures.csv", prof);
  auto tipDistance = [&](const std::string& id) {
    for (size_t i = 0; i < g.count; ++i)
      if (g.ids[i] == id) {
        float dof[HS_NUM_DOFS];
        hs::poseToKernelUnits(dof, g.pose(i));
        HsSkeleton sk;
        hs_skeleton(&prof.rig, dof, &sk);
        HsVec3 d = hs_sub(sk.joint[4], sk.joint[8]);
        return std::sqrt(double(hs_dot(d, d)));
      }
    ADD_FAILURE() << "no gesture " << id;
    return 0.0;
  };
  EXPECT_LT(tipDistance("pinch"), 20.0);
  EXPECT_LT(tipDistance("ok"), 20.0);
  EXPECT_GT(tipDistance("pinch"), 8.0); // not through each other
  EXPECT_GT(tipDistance("open"), 60.0);
}

} // namespace

namespace {

// HANDSYNTH_DATA_DIR set but empty counts as unset: the bundled profiles still load.
TEST(Profile, EmptyDataDirVariableIsUnset) {
  const char* old = std::getenv("HANDSYNTH_DATA_DIR");
  const std::string saved = old ? old : "";
  setenv("HANDSYNTH_DATA_DIR", "", 1);
  EXPECT_EQ(hs::profileDir(), std::string(HANDSYNTH_DATA_DIR) + "/profiles");
  EXPECT_EQ(hs::loadProfile("paper").name, "paper");
  if (old)
    setenv("HANDSYNTH_DATA_DIR", saved.c_str(), 1);
  else
    unsetenv("HANDSYNTH_DATA_DIR");
}

} // namespace

namespace {

// The palm sheet's keys are checked like the rest: a bad rule, a missing section, a hollow out
// of range, and rational section weights (the sheet is polynomial) name the key.
TEST(Profile, MalformedPalmSheetNamesTheKey) {
  const nlohmann::json good = nlohmann::json::parse(bundledText("default"));
  EXPECT_EQ(errorOf(good.dump()), "");
  auto withChange = [&](auto change) {
    nlohmann::json j = good;
    change(j);
    return errorOf(j.dump());
  };
  std::string e = withChange([](nlohmann::json& j) { j["palm"]["rule"] = "mesh"; });
  EXPECT_NE(e.find("palm.rule: expected \"sheet\" or \"tubes\""), std::string::npos) << e;
  e = withChange([](nlohmann::json& j) { j["palm"].erase("mid"); });
  EXPECT_NE(e.find("palm.mid: missing"), std::string::npos) << e;
  e = withChange([](nlohmann::json& j) { j["palm"]["hollow"] = 1.5; });
  EXPECT_NE(e.find("palm.hollow: must be in [0, 1)"), std::string::npos) << e;
  e = withChange([](nlohmann::json& j) { j["palm"]["forearm_length"] = -1; });
  EXPECT_NE(e.find("palm.forearm_length: must be >= 0"), std::string::npos) << e;
  e = withChange([](nlohmann::json& j) { j["chains"]["thumb"]["section_weights"] = {1, 2, 2, 1}; });
  EXPECT_NE(e.find("chains.thumb.section_weights: must be 1"), std::string::npos) << e;
}

} // namespace

namespace {

double segmentDistance(const double* p0, const double* p1, const double* q0, const double* q1) {
  // Closest points of two segments, sampled densely enough for a 0.01 mm answer.
  double best = 1e30;
  for (int a = 0; a <= 200; ++a) {
    double s = a / 200.0, p[3];
    for (int k = 0; k < 3; ++k) p[k] = p0[k] + s * (p1[k] - p0[k]);
    double d[3], e[3];
    for (int k = 0; k < 3; ++k) d[k] = q1[k] - q0[k], e[k] = p[k] - q0[k];
    double len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    double t = std::clamp((e[0] * d[0] + e[1] * d[1] + e[2] * d[2]) / len2, 0.0, 1.0);
    double dist2 = 0;
    for (int k = 0; k < 3; ++k) dist2 += std::pow(p[k] - (q0[k] + t * d[k]), 2);
    best = std::min(best, std::sqrt(dist2));
  }
  return best;
}

// Neighbouring fingers of the default profile do not interpenetrate at rest. At rest every
// finger bone lies in the y = 0 plane with n = +y, and by the convex-hull property each patch
// lies within |e-offset| <= w of its bone axis (the fingertip dome within the axis extended by
// the cap length), so axis distance >= w_a + w_b (w the larger of a bone's and its
// neighbours' half-widths, for the joint rows) rules out contact. The MCP joint row is shared
// with the metacarpal and belongs to the palm, where the tubes overlap by design.
TEST(DefaultProfile, NeighbouringFingersDoNotTouchAtRest) {
  hs::HandProfile prof = hs::loadProfile("default");
  float dof[HS_NUM_DOFS];
  hs::poseToKernelUnits(dof, prof.rest.data());
  HsSkeleton sk;
  hs_skeleton(&prof.rig, dof, &sk);
  auto axis = [&](int c, int b, double* p0, double* p1) {
    const HsBone& bone = sk.bone[c * 4 + b];
    double len = bone.length + (b == 3 ? prof.rig.tip_cap[c] : 0.0f);
    double s[3] = {bone.start.x, bone.start.y, bone.start.z}, d[3] = {bone.d.x, bone.d.y, bone.d.z};
    for (int k = 0; k < 3; ++k) p0[k] = s[k], p1[k] = s[k] + len * d[k];
  };
  auto width = [&](int c, int b) {
    float w = prof.rig.half_width[c][b];
    if (b > 1) w = std::max(w, prof.rig.half_width[c][b - 1]);
    if (b < 3) w = std::max(w, prof.rig.half_width[c][b + 1]);
    return double(w);
  };
  for (int c = 1; c + 1 < HS_NUM_CHAINS; ++c)
    for (int a = 1; a < 4; ++a)
      for (int b = 1; b < 4; ++b) {
        double p0[3], p1[3], q0[3], q1[3];
        axis(c, a, p0, p1);
        axis(c + 1, b, q0, q1);
        EXPECT_GE(segmentDistance(p0, p1, q0, q1), width(c, a) + width(c + 1, b))
            << hs::chainNames()[c] << " bone " << a << " vs " << hs::chainNames()[c + 1] << " bone "
            << b;
      }
}

} // namespace
