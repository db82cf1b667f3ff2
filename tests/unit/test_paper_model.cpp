// The paper's model (shared/paper/MODEL.md) checked against independent expectations: the
// control-point tables of sections 4 and 7 evaluated here from sin/cos, eq. (10) for the
// bottom patches, the joins of section 6 (control points and evaluated surface), the
// skeleton's forward kinematics (section 2) and the rigid global motion.
//
// Conventions of the product: right hand, fingers toward -z, back of the hand +y, positive
// flexion toward the palm, so the paper's alpha = -(sum of the flexions before the bone); the
// paper profile's thumb has rest yaw 35 deg and flexes in the xz plane:
// alpha_thumb = 35 deg - (sum of the flexions before the bone).
#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/random_poses.h"
#include "kernels/hand_model.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kTol = 1e-4;                  // mm, float nets vs double tables
constexpr double kPaperThumbRestYawDeg = 35.0; // data/profiles/paper.json, rest_yaw_deg

using hs_test::D3;

// Chain names in the product's order (0 thumb .. 4 little), for DOF names and messages.
const char* const kChain[5] = {"thumb", "index", "middle", "ring", "little"};

// Flexion DOF names of the movable bones 1..3 of a chain (the joint at the bone's start).
std::string flexDof(int chain, int bone) {
  static const char* const finger[3] = {"_mcp_flex", "_pip_flex", "_dip_flex"};
  static const char* const thumb[3] = {"_cmc_flex", "_mcp_flex", "_ip_flex"};
  return std::string(kChain[chain]) + (chain == 0 ? thumb : finger)[bone - 1];
}

struct Net {
  std::vector<float> ctrl = std::vector<float>(hs::kCtrlFloatsPerPose);
  std::vector<float> joints = std::vector<float>(hs::kJointFloatsPerPose);

  const float* raw(int patch, int i, int j) const {
    return &ctrl[((size_t(patch) * 16) + size_t(i) * 4 + size_t(j)) * 4];
  }
  D3 pt(int patch, int i, int j) const {
    const float* q = raw(patch, i, j);
    return {q[0], q[1], q[2]};
  }
  float w(int patch, int i, int j) const { return raw(patch, i, j)[3]; }
  D3 joint(int k) const { return {joints[k * 3], joints[k * 3 + 1], joints[k * 3 + 2]}; }
};

// Pose in file units (degrees, mm), all zero unless set by name.
struct Pose {
  std::vector<float> v = std::vector<float>(HS_NUM_DOFS, 0.0f);
  void set(const std::string& name, double value) {
    int k = hs::findDof(name);
    ASSERT_GE(k, 0) << name;
    v[size_t(k)] = float(value);
  }
  double get(const std::string& name) const { return v[size_t(hs::findDof(name))]; }
};

Net netFor(const hs::HandProfile& prof, const Pose& pose) {
  float dof[HS_NUM_DOFS];
  hs::poseToKernelUnits(dof, pose.v.data());
  Net n;
  hs::makeSerialEvaluator(hs::buildSharedTopology(hs::kMinTess, prof.rig))
      ->controlNets(n.ctrl.data(), n.joints.data(), prof.rig, dof, 1);
  return n;
}

int upperPatch(int chain, int bone) {
  return chain * 12 + 2 * bone;
}
int bottomPatch(int chain, int bone) {
  return chain * 12 + 2 * bone + 1;
}
// MediaPipe joint index of the start joint of movable bone b (1..3): thumb 1.., index 5...
int startJoint(int chain, int bone) {
  return 4 * chain + bone;
}

// MODEL section 4 table (with eq. (9) for [2,j], [3,j]): upper patch of a finger bone from
// A1, L and alpha in the yz plane, written out literally from the table.
D3 fingerTable(D3 a1, double len, double alpha, int i, int j) {
  const double third = len / 3.0, f = j * len / 3.0; // 0, L/3, 2L/3, L along the bone
  D3 p;
  p.x = (i < 2) ? a1.x - third : a1.x + third; // [0,j],[1,j]: x(A1)-L/3; eq. (9): +L/3
  // [0,j] (and [3,j], which has the y and z of [0,j]):
  p.y = a1.y + f * std::sin(alpha);
  p.z = a1.z - f * std::cos(alpha);
  if (i == 1 || i == 2) { // [1,j] (and [2,j], which has the y and z of [1,j])
    p.y += third * std::sin(kPi / 2 - alpha);
    p.z += third * std::cos(kPi / 2 - alpha);
  }
  return p;
}

// MODEL section 7 table (with eq. (19)): upper patch of a thumb bone in the xz plane.
D3 thumbTable(D3 e2, double len, double alpha, int i, int j) {
  const double third = len / 3.0, f = j * len / 3.0;
  D3 p;
  if (i == 0 || i == 1) { // [0,j]; [1,j] has the x and z of [0,j]
    p.x = e2.x - third * std::sin(kPi / 2 - alpha) - f * std::sin(alpha);
    p.z = e2.z + third * std::cos(kPi / 2 - alpha) - f * std::cos(alpha);
  } else { // [3,j]; [2,j] has the x and z of [3,j]
    p.x = e2.x + third * std::sin(kPi / 2 - alpha) - f * std::sin(alpha);
    p.z = e2.z - third * std::cos(kPi / 2 - alpha) - f * std::cos(alpha);
  }
  p.y = (i == 1 || i == 2) ? e2.y + third : e2.y;
  return p;
}

// The paper's alpha (radians) of movable bone b: finger alpha = -(sum of the flexions of the
// joints before the bone); thumb alpha = 35 deg - (same sum).
double paperAlpha(const Pose& pose, int chain, int bone) {
  double sum = 0;
  for (int k = 1; k <= bone; ++k) sum += pose.get(flexDof(chain, k));
  return (chain == 0 ? kPaperThumbRestYawDeg - sum : -sum) * kDeg;
}

// Flexion sets (degrees) for the three movable joints: uniform 0/10/30/60/90 and mixed ones.
const std::vector<std::array<double, 3>>& fingerSets() {
  static const std::vector<std::array<double, 3>> sets = {
      {0, 0, 0},    {10, 10, 10}, {30, 30, 30}, {60, 60, 60},   {90, 90, 90},
      {20, 45, 10}, {-20, 80, 5}, {75, -5, 60}, {-30, 110, 90}, {45, 0, -10}};
  return sets;
}
const std::vector<std::array<double, 3>>& thumbSets() {
  static const std::vector<std::array<double, 3>> sets = {
      {0, 0, 0},     {10, 10, 10}, {30, 30, 30}, {60, 60, 60}, {-20, 70, 90},
      {15, -10, 45}, {50, 5, -20}, {-5, 35, 0},  {60, 70, 90}, {0, 0, 60}};
  return sets;
}

// Pose k of the paper-table tests: finger c uses set (k + c) so the fingers differ (mixed),
// the thumb uses thumb set k. Abduction, global rotation and translation stay 0.
Pose paperPose(size_t k) {
  Pose pose;
  for (int c = 1; c < 5; ++c) {
    const auto& s = fingerSets()[(k + size_t(c)) % fingerSets().size()];
    for (int b = 1; b <= 3; ++b) pose.set(flexDof(c, b), s[size_t(b - 1)]);
  }
  const auto& t = thumbSets()[k % thumbSets().size()];
  for (int b = 1; b <= 3; ++b) pose.set(flexDof(0, b), t[size_t(b - 1)]);
  return pose;
}

D3 rootOf(const hs::HandProfile& prof, int c) {
  return {prof.rig.root[c][0], prof.rig.root[c][1], prof.rig.root[c][2]};
}

// ---- Skeleton: the joints follow our own forward kinematics in the yz (xz) plane ----------

TEST(PaperTables, JointPositionsFollowPlanarKinematics) {
  hs::HandProfile prof = hs::loadProfile("paper");
  for (size_t k = 0; k < fingerSets().size(); ++k) {
    Pose pose = paperPose(k);
    Net net = netFor(prof, pose);
    EXPECT_LT(norm(net.joint(0)), 1e-12) << "wrist point 0 at the origin";
    for (int c = 0; c < 5; ++c) {
      D3 a = rootOf(prof, c);
      EXPECT_LT(dist(net.joint(startJoint(c, 1)), a), kTol) << kChain[c] << " root, pose " << k;
      for (int b = 1; b <= 3; ++b) {
        double len = prof.rig.length[c][b - 1], al = paperAlpha(pose, c, b);
        // Fingers: A2 = A1 + L (0, sin a, -cos a); thumb: E3 = E2 + L (-sin a, 0, -cos a).
        D3 d = c == 0 ? D3{-std::sin(al), 0, -std::cos(al)} : D3{0, std::sin(al), -std::cos(al)};
        a = a + len * d;
        D3 got = net.joint(startJoint(c, b) + 1);
        EXPECT_LT(dist(got, a), kTol) << kChain[c] << " joint after bone " << b << ", pose " << k
                                      << ": got " << str(got) << " want " << str(a);
      }
    }
  }
}

// ---- Section 4: finger upper patches, interior rows (rows 0 and 3 are joined) ------------

TEST(PaperTables, FingerUpperPatchesMatchSection4Table) {
  hs::HandProfile prof = hs::loadProfile("paper");
  for (size_t k = 0; k < fingerSets().size(); ++k) {
    Pose pose = paperPose(k);
    Net net = netFor(prof, pose);
    for (int c = 1; c < 5; ++c)
      for (int b = 1; b <= 3; ++b) {
        D3 a1 = net.joint(startJoint(c, b));
        double len = prof.rig.length[c][b - 1], al = paperAlpha(pose, c, b);
        // The distal bone's end row is not joined to anything: it must match the table too.
        int last_row = b == 3 ? 3 : 2;
        for (int i = 0; i < 4; ++i)
          for (int j = 1; j <= last_row; ++j) {
            D3 want = fingerTable(a1, len, al, i, j), got = net.pt(upperPatch(c, b), i, j);
            EXPECT_LT(dist(got, want), kTol)
                << kChain[c] << " bone " << b << " H[" << i << "][" << j << "] pose " << k
                << " alpha " << al / kDeg << " deg: got " << str(got) << " want " << str(want);
            EXPECT_EQ(net.w(upperPatch(c, b), i, j), 1.0f) << "paper weights are 1";
          }
      }
  }
}

// ---- Section 7: thumb upper patches ----------------------------------------------------

TEST(PaperTables, ThumbUpperPatchesMatchSection7Table) {
  hs::HandProfile prof = hs::loadProfile("paper");
  for (size_t k = 0; k < thumbSets().size(); ++k) {
    Pose pose = paperPose(k);
    Net net = netFor(prof, pose);
    for (int b = 1; b <= 3; ++b) {
      D3 e2 = net.joint(startJoint(0, b));
      double len = prof.rig.length[0][b - 1], al = paperAlpha(pose, 0, b);
      int last_row = b == 3 ? 3 : 2;
      for (int i = 0; i < 4; ++i)
        for (int j = 1; j <= last_row; ++j) {
          D3 want = thumbTable(e2, len, al, i, j), got = net.pt(upperPatch(0, b), i, j);
          EXPECT_LT(dist(got, want), kTol)
              << "thumb bone " << b << " H[" << i << "][" << j << "] pose " << k << " alpha "
              << al / kDeg << " deg: got " << str(got) << " want " << str(want);
        }
    }
  }
}

// ---- An unjoined bone built by hand: the whole table and eq. (10) -------------------------

// Upper and bottom patch of one bone through hs_upper_point and hs_reflect_bottom.
void buildUnjoined(const HsBone& bone, float r, float* upper, float* bottom) {
  const float weight[4] = {1, 1, 1, 1};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      HsVec3 p = hs_upper_point(bone, r, r, i, j);
      float* q = upper + (i * 4 + j) * 4;
      q[0] = p.x, q[1] = p.y, q[2] = p.z, q[3] = 1.0f;
    }
  hs_reflect_bottom(bottom, upper, weight);
}

D3 at(const float* patch, int i, int j) {
  const float* q = patch + (i * 4 + j) * 4;
  return {q[0], q[1], q[2]};
}

// Eq. (10) and the reversed v, checked against upper points given in double.
void expectEq10(const float* bottom, D3 (*h)(int, int), const std::string& what) {
  // The literal example of the text: D[1,3] = H[0,0] - (H[1,0] - H[0,0]).
  EXPECT_LT(dist(at(bottom, 1, 3), h(0, 0) - (h(1, 0) - h(0, 0))), kTol) << what;
  for (int j = 0; j < 4; ++j) {
    // Shared side columns, v reversed: D[i][3-j] pairs with H[i][j].
    EXPECT_LT(dist(at(bottom, 0, 3 - j), h(0, j)), kTol) << what << " D[0][" << 3 - j << "]";
    EXPECT_LT(dist(at(bottom, 3, 3 - j), h(3, j)), kTol) << what << " D[3][" << 3 - j << "]";
    // Point reflection of the inner points through the shared side points.
    EXPECT_LT(dist(at(bottom, 1, 3 - j), h(0, j) - (h(1, j) - h(0, j))), kTol)
        << what << " D[1][" << 3 - j << "]";
    EXPECT_LT(dist(at(bottom, 2, 3 - j), h(3, j) - (h(2, j) - h(3, j))), kTol)
        << what << " D[2][" << 3 - j << "]";
    for (int i = 0; i < 4; ++i) EXPECT_EQ(bottom[(i * 4 + j) * 4 + 3], 1.0f) << what;
  }
}

// Hand-built bones: start, alpha, length (shared with the static table callbacks below).
D3 g_start;
double g_len = 0, g_alpha = 0;
D3 fingerH(int i, int j) {
  return fingerTable(g_start, g_len, g_alpha, i, j);
}
D3 thumbH(int i, int j) {
  return thumbTable(g_start, g_len, g_alpha, i, j);
}

TEST(PaperTables, UnjoinedFingerBoneAllRowsAndEq10) {
  for (double alpha_deg : {0.0, 25.0, -40.0, -90.0, 120.0}) {
    g_start = {3.5, -2.0, -61.0};
    g_len = 27.0;
    g_alpha = alpha_deg * kDeg;
    const double a = g_alpha;
    HsBone bone;
    bone.start = hs_v3(float(g_start.x), float(g_start.y), float(g_start.z));
    bone.d = hs_v3(0.0f, float(std::sin(a)), float(-std::cos(a)));
    bone.n = hs_v3(0.0f, float(std::cos(a)), float(std::sin(a)));
    bone.e = hs_cross(bone.d, bone.n); // = (1, 0, 0)
    bone.length = float(g_len);
    float upper[64], bottom[64];
    buildUnjoined(bone, float(g_len / 3.0), upper, bottom);
    std::string what = "finger alpha " + std::to_string(alpha_deg);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        EXPECT_LT(dist(at(upper, i, j), fingerH(i, j)), kTol)
            << what << " H[" << i << "][" << j << "] got " << str(at(upper, i, j)) << " want "
            << str(fingerH(i, j));
    expectEq10(bottom, fingerH, what);
    // The full cross-section polygon (-r,0),(-r,r),(r,r),(r,0),(r,-r),(-r,-r) in (e, n).
    D3 e{1, 0, 0}, n{0, std::cos(a), std::sin(a)};
    double r = g_len / 3.0;
    for (int j = 0; j < 4; ++j) {
      D3 c = g_start + (j * g_len / 3.0) * D3{0, std::sin(a), -std::cos(a)};
      D3 d1 = at(bottom, 1, 3 - j) - c, d2 = at(bottom, 2, 3 - j) - c;
      EXPECT_NEAR(dot(d1, e), -r, kTol) << what;
      EXPECT_NEAR(dot(d1, n), -r, kTol) << what;
      EXPECT_NEAR(dot(d2, e), r, kTol) << what;
      EXPECT_NEAR(dot(d2, n), -r, kTol) << what;
    }
  }
}

TEST(PaperTables, UnjoinedThumbBoneAllRowsAndEq10) {
  for (double alpha_deg : {35.0, 0.0, 60.0, -20.0}) {
    g_start = {-27.0, 0.0, -16.0};
    g_len = 31.5;
    g_alpha = alpha_deg * kDeg;
    const double a = g_alpha;
    HsBone bone;
    bone.start = hs_v3(float(g_start.x), float(g_start.y), float(g_start.z));
    bone.d = hs_v3(float(-std::sin(a)), 0.0f, float(-std::cos(a)));
    bone.n = hs_v3(0.0f, 1.0f, 0.0f);
    bone.e = hs_cross(bone.d, bone.n); // = (cos a, 0, -sin a), MODEL section 7
    EXPECT_NEAR(bone.e.x, std::cos(a), 1e-6);
    EXPECT_NEAR(bone.e.y, 0.0, 1e-6);
    EXPECT_NEAR(bone.e.z, -std::sin(a), 1e-6);
    bone.length = float(g_len);
    float upper[64], bottom[64];
    buildUnjoined(bone, float(g_len / 3.0), upper, bottom);
    std::string what = "thumb alpha " + std::to_string(alpha_deg);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        EXPECT_LT(dist(at(upper, i, j), thumbH(i, j)), kTol)
            << what << " H[" << i << "][" << j << "] got " << str(at(upper, i, j)) << " want "
            << str(thumbH(i, j));
    expectEq10(bottom, thumbH, what);
  }
}

// ---- Eq. (10) on the bottom patches of the full net ---------------------------------------

TEST(PaperTables, BottomPatchesOfFullNetFollowEq10) {
  for (const char* name : {"paper", "default", "tubes"}) {
    hs::HandProfile prof = hs::loadProfile(name);
    for (size_t k = 0; k < 4; ++k) {
      Pose pose = paperPose(k * 3);
      Net net = netFor(prof, pose);
      for (int c = 0; c < 5; ++c)
        for (int b = 0; b < 4; ++b) {
          // The palm sheet cuts the thumb's patches in two (the same surface; its halves are
          // not reflections of each other) and replaces the fixed bones.
          if (prof.rig.palm_rule == HS_PALM_SHEET && (c == 0 || b == 0)) continue;
          int up = upperPatch(c, b), bo = bottomPatch(c, b);
          for (int j = 0; j < 4; ++j) {
            std::string what = std::string(name) + " " + kChain[c] + " bone " + std::to_string(b) +
                               " j " + std::to_string(j);
            // Shared side columns: the same points, bit for bit.
            for (int i : {0, 3})
              for (int comp = 0; comp < 4; ++comp)
                EXPECT_EQ(net.raw(bo, i, 3 - j)[comp], net.raw(up, i, j)[comp]) << what;
            D3 h0 = net.pt(up, 0, j), h1 = net.pt(up, 1, j), h2 = net.pt(up, 2, j),
               h3 = net.pt(up, 3, j);
            // Rows at a joint (j = 3 before the next bone, j = 0 after the previous one) take
            // the palm-side crease rule of MODEL section 6 instead (Joins tests).
            bool joint_row = (j == 3 && b < 3) || (j == 0 && b > 0);
            if (!joint_row) {
              EXPECT_LT(dist(net.pt(bo, 1, 3 - j), h0 - (h1 - h0)), kTol) << what;
              EXPECT_LT(dist(net.pt(bo, 2, 3 - j), h3 - (h2 - h3)), kTol) << what;
            }
            for (int i = 0; i < 4; ++i) EXPECT_EQ(net.w(bo, i, 3 - j), net.w(up, i, j)) << what;
          }
        }
    }
  }
}

// ---- Global rigid motion ------------------------------------------------------------------

struct Mat3 {
  double m[3][3];
};
Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r.m[i][j] += a.m[i][k] * b.m[k][j];
  return r;
}
D3 apply(const Mat3& a, D3 v) {
  return {a.m[0][0] * v.x + a.m[0][1] * v.y + a.m[0][2] * v.z,
          a.m[1][0] * v.x + a.m[1][1] * v.y + a.m[1][2] * v.z,
          a.m[2][0] * v.x + a.m[2][1] * v.y + a.m[2][2] * v.z};
}

TEST(PaperTables, GlobalRotationTranslationMovesEveryPointRigidly) {
  const double rx = 30, ry = -50, rz = 70; // degrees
  const D3 t{12.5, -34.0, 56.0};
  const double cx = std::cos(rx * kDeg), sx = std::sin(rx * kDeg);
  const double cy = std::cos(ry * kDeg), sy = std::sin(ry * kDeg);
  const double cz = std::cos(rz * kDeg), sz = std::sin(rz * kDeg);
  const Mat3 Rx{{{1, 0, 0}, {0, cx, -sx}, {0, sx, cx}}};
  const Mat3 Ry{{{cy, 0, sy}, {0, 1, 0}, {-sy, 0, cy}}};
  const Mat3 Rz{{{cz, -sz, 0}, {sz, cz, 0}, {0, 0, 1}}};
  const Mat3 R = mul(Rz, mul(Ry, Rx)); // x applied first
  for (const char* name : {"paper", "default", "tubes"}) {
    hs::HandProfile prof = hs::loadProfile(name);
    Pose rest = paperPose(5);
    if (std::string(name) == "default") { // abduction too where the profile has it
      rest.set("index_mcp_abd", 12);
      rest.set("little_mcp_abd", -8);
      rest.set("thumb_cmc_abd", 30);
    }
    Pose moved = rest;
    moved.set("rot_x", rx);
    moved.set("rot_y", ry);
    moved.set("rot_z", rz);
    moved.set("tx", t.x);
    moved.set("ty", t.y);
    moved.set("tz", t.z);
    Net a = netFor(prof, rest), b = netFor(prof, moved);
    const hs::Topology topo = hs::buildTopology(hs::kMinTess, prof.rig);
    size_t bad = 0;
    for (const hs::PatchInfo& info : topo.patches) // the evaluated nets
      for (int i = 0, p = info.slot; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
          D3 want = apply(R, a.pt(p, i, j)) + t, got = b.pt(p, i, j);
          if (dist(want, got) > 1e-3 && bad++ < 5)
            ADD_FAILURE() << name << " patch " << p << " [" << i << "][" << j << "]: got "
                          << str(got) << " want " << str(want);
          EXPECT_EQ(a.w(p, i, j), b.w(p, i, j));
        }
    EXPECT_EQ(bad, 0u) << name;
    for (int k = 0; k < HS_NUM_JOINTS; ++k)
      EXPECT_LT(dist(apply(R, a.joint(k)) + t, b.joint(k)), 1e-3) << name << " joint " << k;
  }
}

// ---- Section 6: joins -----------------------------------------------------------------------

// Random pose `trial` of `seed` inside the profile's limits (hs::randomPoses), global rotation
// included, translation within +-40 mm.
Pose randomPose(const hs::HandProfile& prof, uint64_t seed, int trial) {
  Pose pose;
  hs::RandomPoseRange range;
  range.max_translation_mm = 40;
  hs::randomPoses(pose.v.data(), prof, seed, size_t(trial), 1, range);
  return pose;
}

TEST(Joins, ControlPointsOfConsecutiveBones) {
  for (const char* name : {"paper", "default", "tubes"}) {
    hs::HandProfile prof = hs::loadProfile(name);
    const hs::Topology topo = hs::buildTopology(hs::kMinTess, prof.rig);
    for (int trial = 0; trial < 20; ++trial) {
      Pose pose = trial == 0 ? Pose() : randomPose(prof, 2024, trial);
      Net net = netFor(prof, pose);
      for (int c = 0; c < 5; ++c)
        for (int b = 0; b + 1 < 4; ++b) {
          // Joins between evaluated bones only (the palm sheet replaces the fixed bones and
          // the thumb metacarpal: tests/unit/test_palm.cpp).
          if (topo.patchOfSlot(upperPatch(c, b)) < 0) continue;
          std::string what = std::string(name) + " trial " + std::to_string(trial) + " " +
                             kChain[c] + " bones " + std::to_string(b) + "-" +
                             std::to_string(b + 1);
          int h1 = upperPatch(c, b), h2 = upperPatch(c, b + 1);
          int d1 = bottomPatch(c, b), d2 = bottomPatch(c, b + 1);
          for (int i = 0; i < 4; ++i) {
            // Upper: the shared row, exactly.
            EXPECT_EQ(std::memcmp(net.raw(h1, i, 3), net.raw(h2, i, 0), 16), 0) << what;
            // ... at the midpoint of H1[i][2] and H2[i][1].
            D3 m = 0.5 * (net.pt(h1, i, 2) + net.pt(h2, i, 1));
            EXPECT_LT(dist(net.pt(h1, i, 3), m), kTol) << what << " i " << i;
            // ... which makes H1[i][2], H1[i][3], H2[i][1] collinear (sine of the angle).
            D3 u = net.pt(h1, i, 3) - net.pt(h1, i, 2), v = net.pt(h2, i, 1) - net.pt(h1, i, 3);
            EXPECT_GT(norm(u), 0.1) << what;
            EXPECT_LT(norm(cross(u, v)) / (norm(u) * norm(v)), 1e-4) << what << " i " << i;
            // Bottom: C0, the boundary rows are the same points bit for bit.
            EXPECT_EQ(std::memcmp(net.raw(d1, i, 0), net.raw(d2, i, 3), 16), 0) << what;
          }
        }
    }
  }
}

struct Surface {
  std::vector<float> pos, nrm;
  int grid = 0;
  const float* p(int patch, int a, int k) const {
    return &pos[((size_t(patch) * grid + size_t(a)) * grid + size_t(k)) * 3];
  }
  D3 n(int patch, int a, int k) const {
    const float* q = &nrm[((size_t(patch) * grid + size_t(a)) * grid + size_t(k)) * 3];
    return {q[0], q[1], q[2]};
  }
};

Surface surfaceFor(const hs::Topology& topo, const Net& net) {
  Surface s;
  s.grid = topo.grid;
  s.pos.resize(topo.vertex_count * 3);
  s.nrm.resize(topo.vertex_count * 3);
  hs::makeSerialEvaluator(hs::borrowTopology(topo))
      ->surfaces(s.pos.data(), s.nrm.data(), net.ctrl.data(), 1);
  return s;
}

double angleDeg(D3 a, D3 b) {
  double c = dot(a, b) / (norm(a) * norm(b));
  return std::acos(std::max(-1.0, std::min(1.0, c))) / kDeg;
}

// Back side (upper patches): tangent plane continuous across every knuckle, any pose.
TEST(Joins, UpperSurfaceNormalsContinuousAcrossKnuckles) {
  const int tess = 8;
  for (const char* name : {"paper", "default", "tubes"}) {
    hs::HandProfile prof = hs::loadProfile(name);
    hs::Topology topo = hs::buildTopology(tess, prof.rig);
    for (int trial = 0; trial < 10; ++trial) {
      Pose pose = trial == 0 ? Pose() : randomPose(prof, 77, trial);
      Surface s = surfaceFor(topo, netFor(prof, pose));
      for (int c = 0; c < 5; ++c)
        for (int b = 0; b + 1 < 4; ++b) {
          int h1 = topo.patchOfSlot(upperPatch(c, b)), h2 = topo.patchOfSlot(upperPatch(c, b + 1));
          if (h1 < 0) continue; // a bone the palm sheet replaces
          for (int k = 0; k <= tess; ++k) {
            std::string what = std::string(name) + " trial " + std::to_string(trial) + " " +
                               kChain[c] + " bones " + std::to_string(b) + "-" +
                               std::to_string(b + 1) + " u column " + std::to_string(k);
            // Shared row: same positions bit for bit (end row v = 1 of H1, start row v = 0 of H2).
            EXPECT_EQ(std::memcmp(s.p(h1, tess, k), s.p(h2, 0, k), 12), 0) << what;
            D3 n1 = s.n(h1, tess, k), n2 = s.n(h2, 0, k);
            EXPECT_LT(dist(n1, n2), 1e-3) << what << ": " << str(n1) << " vs " << str(n2);
          }
        }
    }
  }
}

// Palm side (bottom patches): MODEL section 6 joins them C0 only and "assumes a sharp crease
// there, as on the palm side of a real bent finger". With the joint bent 60 degrees the normals
// of the two bottom patches on their shared row (palm centre line, u = 1/2) must differ by a
// clear angle; with the joint straight (paper profile) they agree. The back side stays smooth.
TEST(Joins, BottomSurfaceCreasesAtBentJoint) {
  const int tess = 8, mid = tess / 2;
  hs::HandProfile prof = hs::loadProfile("paper");
  hs::Topology topo = hs::buildTopology(tess, prof.rig);
  for (int c = 1; c < 5; ++c)
    for (int b = 0; b + 1 < 4; ++b) {
      // Bend only the joint between bones b and b+1 (the flexion of bone b+1).
      for (double bend : {0.0, 60.0}) {
        Pose pose;
        pose.set(flexDof(c, b + 1), bend);
        Surface s = surfaceFor(topo, netFor(prof, pose));
        int d1 = bottomPatch(c, b), d2 = bottomPatch(c, b + 1);
        int h1 = upperPatch(c, b), h2 = upperPatch(c, b + 1);
        // Bottom v runs the other way: D1's start row (a = 0) meets D2's end row (a = T).
        EXPECT_EQ(std::memcmp(s.p(d1, 0, mid), s.p(d2, tess, mid), 12), 0);
        double palm = angleDeg(s.n(d1, 0, mid), s.n(d2, tess, mid));
        double back = angleDeg(s.n(h1, tess, mid), s.n(h2, 0, mid));
        std::string what = std::string(kChain[c]) + " joint " + flexDof(c, b + 1) + " bent " +
                           std::to_string(int(bend)) + " deg: palm-side normal angle " +
                           std::to_string(palm) + " deg, back-side " + std::to_string(back) +
                           " deg";
        EXPECT_LT(back, 0.06) << what;
        // At DOF 0 the PIP and DIP are straight; the MCP is not (the metacarpal runs from its
        // carpal base to the knuckle, at an angle to the finger), so it keeps a small crease.
        if (bend == 0.0 && b > 0)
          EXPECT_LT(palm, 0.06) << what;
        else if (bend == 0.0)
          EXPECT_LT(palm, 2.0) << what;
        else
          EXPECT_GT(palm, 10.0) << what << " (MODEL section 6: crease on the palm side)";
      }
    }
}

} // namespace
