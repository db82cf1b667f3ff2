// The rational bicubic evaluator (hs_basis_table, hs_eval_patch_row) against a slow double
// precision reference (de Casteljau on homogeneous points), its invariances, and the
// orientation of the hand's normals (tubes point away from the bone axis, cap apexes along
// the bone).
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
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using E3 = hs_test::D3;

E3 load(const float* q) {
  return {q[0], q[1], q[2]};
}

// ---- Reference evaluator ------------------------------------------------------------------

struct Hom {
  double x = 0, y = 0, z = 0, w = 0;
};
Hom lerp(const Hom& a, const Hom& b, double t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.z + t * (b.z - a.z),
          a.w + t * (b.w - a.w)};
}
Hom sub(const Hom& a, const Hom& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z, a.w - b.w};
}
Hom scale(double s, const Hom& a) {
  return {s * a.x, s * a.y, s * a.z, s * a.w};
}

// Cubic de Casteljau: value and first derivative (3 (b1 - b0) of the second-to-last level).
void casteljau(const Hom p[4], double t, Hom& value, Hom& deriv) {
  Hom a[3], b[2];
  for (int k = 0; k < 3; ++k) a[k] = lerp(p[k], p[k + 1], t);
  for (int k = 0; k < 2; ++k) b[k] = lerp(a[k], a[k + 1], t);
  value = lerp(b[0], b[1], t);
  deriv = scale(3.0, sub(b[1], b[0]));
}

struct RefPoint {
  E3 p, pu, pv;
};

// ctrl: 16 x (x, y, z, w), point [i][j] at (i*4+j)*4; u runs over i, v over j.
RefPoint reference(const float* ctrl, double u, double v) {
  Hom q[4], qv[4];
  for (int i = 0; i < 4; ++i) {
    Hom col[4];
    for (int j = 0; j < 4; ++j) {
      const float* c = ctrl + (i * 4 + j) * 4;
      double w = c[3];
      col[j] = {w * c[0], w * c[1], w * c[2], w};
    }
    casteljau(col, v, q[i], qv[i]);
  }
  Hom s, su, sv, unused;
  casteljau(q, u, s, su);
  casteljau(qv, u, sv, unused);
  RefPoint r;
  r.p = {s.x / s.w, s.y / s.w, s.z / s.w};
  // Quotient rule: P_u = (A_u - P W_u) / W.
  r.pu = (1.0 / s.w) * (E3{su.x, su.y, su.z} - su.w * r.p);
  r.pv = (1.0 / s.w) * (E3{sv.x, sv.y, sv.z} - sv.w * r.p);
  return r;
}

// A random, well-conditioned rational patch: a noisy, curved 4x4 grid of side ~3 * `size`,
// rotated and translated at random, weights in [0.5, 2].
std::vector<float> randomPatch(std::mt19937& rng, double size = 10.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), wdist(0.5, 2.0), tdist(-50.0, 50.0);
  // Random rotation from a random unit quaternion.
  double qw = u(rng), qx = u(rng), qy = u(rng), qz = u(rng);
  double qn = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  qw /= qn, qx /= qn, qy /= qn, qz /= qn;
  const double R[3][3] = {
      {1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)},
      {2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)},
      {2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)}};
  E3 t{tdist(rng), tdist(rng), tdist(rng)};
  std::vector<float> ctrl(64);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      E3 p{(i - 1.5 + 0.2 * u(rng)) * size, (j - 1.5 + 0.2 * u(rng)) * size, 0.6 * size * u(rng)};
      E3 q{R[0][0] * p.x + R[0][1] * p.y + R[0][2] * p.z,
           R[1][0] * p.x + R[1][1] * p.y + R[1][2] * p.z,
           R[2][0] * p.x + R[2][1] * p.y + R[2][2] * p.z};
      q = q + t;
      float* c = &ctrl[size_t(i * 4 + j) * 4];
      c[0] = float(q.x), c[1] = float(q.y), c[2] = float(q.z), c[3] = float(wdist(rng));
    }
  return ctrl;
}

double patchSize(const std::vector<float>& ctrl) {
  E3 lo{1e30, 1e30, 1e30}, hi{-1e30, -1e30, -1e30};
  for (int k = 0; k < 16; ++k) {
    E3 p = load(&ctrl[size_t(k) * 4]);
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  return norm(hi - lo);
}

struct Basis {
  std::vector<float> b, db;
  explicit Basis(int tess) : b(size_t(tess + 1) * 4), db(size_t(tess + 1) * 4) {
    hs_basis_table(tess, b.data(), db.data());
  }
};

// All rows of one patch through hs_eval_patch_row (no topology involved).
void evalPatch(const std::vector<float>& ctrl, int tess, const Basis& basis,
               std::vector<float>& pos, std::vector<float>& nrm) {
  size_t g = size_t(tess) + 1;
  pos.assign(g * g * 3, 0.0f);
  nrm.assign(g * g * 3, 0.0f);
  for (int a = 0; a <= tess; ++a)
    hs_eval_patch_row(ctrl.data(), tess, a, HS_COLLAPSE_NONE, basis.b.data(), basis.db.data(),
                      &pos[size_t(a) * g * 3], &nrm[size_t(a) * g * 3]);
}

// The reference itself: its analytic derivatives agree with central differences.
TEST(Evaluator, ReferenceDerivativesMatchFiniteDifferences) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    std::vector<float> ctrl = randomPatch(rng);
    for (double u : {0.1, 0.5, 0.83})
      for (double v : {0.2, 0.47, 0.9}) {
        const double h = 1e-5;
        RefPoint r = reference(ctrl.data(), u, v);
        E3 fu =
            (0.5 / h) * (reference(ctrl.data(), u + h, v).p - reference(ctrl.data(), u - h, v).p);
        E3 fv =
            (0.5 / h) * (reference(ctrl.data(), u, v + h).p - reference(ctrl.data(), u, v - h).p);
        EXPECT_LT(norm(fu - r.pu), 1e-5 * norm(r.pu));
        EXPECT_LT(norm(fv - r.pv), 1e-5 * norm(r.pv));
      }
  }
}

TEST(Evaluator, MatchesDoublePrecisionReferenceOnRandomRationalPatches) {
  std::mt19937 rng(11);
  for (int tess : {2, 5, 8, 16}) {
    Basis basis(tess);
    for (int trial = 0; trial < 25; ++trial) {
      std::vector<float> ctrl = randomPatch(rng), pos, nrm;
      double size = patchSize(ctrl);
      evalPatch(ctrl, tess, basis, pos, nrm);
      double worst_pos = 0, worst_nrm = 0;
      for (int a = 0; a <= tess; ++a)
        for (int k = 0; k <= tess; ++k) {
          size_t idx = (size_t(a) * size_t(tess + 1) + size_t(k)) * 3;
          RefPoint r = reference(ctrl.data(), double(k) / tess, double(a) / tess);
          E3 n_ref = unit(cross(r.pu, r.pv));
          worst_pos = std::max(worst_pos, norm(load(&pos[idx]) - r.p) / size);
          worst_nrm = std::max(worst_nrm, norm(load(&nrm[idx]) - n_ref));
        }
      EXPECT_LT(worst_pos, 1e-4) << "T=" << tess << " trial " << trial;
      EXPECT_LT(worst_nrm, 1e-4) << "T=" << tess << " trial " << trial;
    }
  }
}

TEST(Evaluator, BasisTablePartitionOfUnitySymmetryEndpoints) {
  for (int tess : {2, 3, 8, 16}) {
    Basis basis(tess);
    // Table layout: B_j(k/T) at [j * (T+1) + k].
    auto B = [&](int k, int j) { return basis.b[size_t(j * (tess + 1) + k)]; };
    auto dB = [&](int k, int j) { return basis.db[size_t(j * (tess + 1) + k)]; };
    for (int k = 0; k <= tess; ++k) {
      double t = double(k) / tess, s = 1.0 - t;
      const double bern[4] = {s * s * s, 3 * t * s * s, 3 * t * t * s, t * t * t};
      const double dbern[4] = {-3 * s * s, 3 * s * s - 6 * t * s, 6 * t * s - 3 * t * t, 3 * t * t};
      double sum = 0, dsum = 0;
      for (int j = 0; j < 4; ++j) {
        sum += B(k, j);
        dsum += dB(k, j);
        EXPECT_NEAR(B(k, j), bern[j], 1e-6) << "T=" << tess << " k " << k << " j " << j;
        EXPECT_NEAR(dB(k, j), dbern[j], 1e-5) << "T=" << tess << " k " << k << " j " << j;
        // Symmetry, bit for bit.
        EXPECT_EQ(B(tess - k, j), B(k, 3 - j)) << "T=" << tess << " k " << k << " j " << j;
        EXPECT_EQ(dB(tess - k, j), -dB(k, 3 - j)) << "T=" << tess << " k " << k << " j " << j;
      }
      EXPECT_NEAR(sum, 1.0, 1e-6) << "T=" << tess << " k " << k;
      EXPECT_NEAR(dsum, 0.0, 1e-6) << "T=" << tess << " k " << k;
    }
    for (int j = 0; j < 4; ++j) {
      EXPECT_EQ(B(0, j), j == 0 ? 1.0f : 0.0f) << "T=" << tess;
      EXPECT_EQ(B(tess, j), j == 3 ? 1.0f : 0.0f) << "T=" << tess;
    }
  }
}

TEST(Evaluator, AffineAndProjectiveInvariance) {
  std::mt19937 rng(23);
  const int tess = 8;
  Basis basis(tess);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<float> ctrl = randomPatch(rng), moved = ctrl, heavy = ctrl;
    const E3 t{123.0, -45.5, 67.25};
    for (int k = 0; k < 16; ++k) {
      moved[size_t(k) * 4 + 0] += float(t.x);
      moved[size_t(k) * 4 + 1] += float(t.y);
      moved[size_t(k) * 4 + 2] += float(t.z);
      heavy[size_t(k) * 4 + 3] *= 3.0f;
    }
    double size = patchSize(ctrl);
    std::vector<float> p0, n0, p1, n1, p2, n2;
    evalPatch(ctrl, tess, basis, p0, n0);
    evalPatch(moved, tess, basis, p1, n1);
    evalPatch(heavy, tess, basis, p2, n2);
    double worst_affine = 0, worst_proj = 0, worst_n = 0;
    for (size_t v = 0; v < p0.size() / 3; ++v) {
      E3 a = load(&p0[v * 3]), b = load(&p1[v * 3]), c = load(&p2[v * 3]);
      worst_affine = std::max(worst_affine, norm(b - (a + t)) / size);
      worst_proj = std::max(worst_proj, norm(c - a) / size);
      worst_n = std::max(worst_n, std::max(norm(load(&n1[v * 3]) - load(&n0[v * 3])),
                                           norm(load(&n2[v * 3]) - load(&n0[v * 3]))));
    }
    EXPECT_LT(worst_affine, 1e-4) << "trial " << trial;
    EXPECT_LT(worst_proj, 1e-5) << "trial " << trial;
    EXPECT_LT(worst_n, 1e-4) << "trial " << trial;
  }
}

// ---- The hand: normals point out ------------------------------------------------------------

std::vector<float> kernelDofs(const std::vector<float>& file_units) {
  std::vector<float> dof(HS_NUM_DOFS);
  hs::poseToKernelUnits(dof.data(), file_units.data());
  return dof;
}

// Random pose `trial` of `seed` inside the profile's limits (hs::randomPoses); the joint
// angles (not the global rotation) also inside [-max_joint_deg, max_joint_deg]; translation
// within +-40 mm.
std::vector<float> randomPose(const hs::HandProfile& prof, uint64_t seed, int trial,
                              double max_joint_deg = 1e9) {
  std::vector<float> pose(HS_NUM_DOFS);
  hs::RandomPoseRange range;
  range.max_joint_deg = max_joint_deg;
  range.max_translation_mm = 40;
  hs::randomPoses(pose.data(), prof, seed, size_t(trial), 1, range);
  return pose;
}

struct Evaluated {
  std::vector<float> ctrl, pos, nrm;
  HsSkeleton sk;
};

Evaluated evaluateHand(const hs::HandProfile& prof, const hs::Topology& topo,
                       const std::vector<float>& pose) {
  std::vector<float> dof = kernelDofs(pose);
  Evaluated e;
  hs_skeleton(&prof.rig, dof.data(), &e.sk); // bone frames, independent of the net
  hs::PosedBatch hand = hs::posedMesh(prof, topo, pose.data());
  e.ctrl = std::move(hand.ctrl);
  e.pos = std::move(hand.positions);
  e.nrm = std::move(hand.normals);
  return e;
}

E3 v3(HsVec3 a) {
  return {a.x, a.y, a.z};
}

// Angle (degrees) between the directions of two bones.
double bendDeg(const HsBone& a, const HsBone& b) {
  double c = dot(v3(a.d), v3(b.d)) / (norm(v3(a.d)) * norm(v3(b.d)));
  return std::acos(std::max(-1.0, std::min(1.0, c))) * 180.0 / 3.14159265358979323846;
}

// Every vertex of every tube patch (not the caps) has its normal pointing away from the bone's
// axis segment: n . (x - closest point of start + s d, s in [0, L]) > 0, at rest and in random
// poses whose joint angles stay within +-max_joint_deg. The failure report separates vertices
// on a joined knuckle row (the MODEL section 6 join) from the rest and gives the knuckle's bend.
void checkTubeNormals(double max_joint_deg, int trials, unsigned seed,
                      std::vector<const char*> profiles = {"default", "paper", "tubes"}) {
  const int tess = 8;
  for (const char* name : profiles) {
    hs::HandProfile prof = hs::loadProfile(name);
    hs::Topology topo = hs::buildTopology(tess, prof.rig);
    const int g = topo.grid;
    const size_t per_patch = size_t(g) * size_t(g);
    for (int trial = 0; trial < trials; ++trial) {
      std::vector<float> pose = trial == 0 ? std::vector<float>(prof.rest.begin(), prof.rest.end())
                                           : randomPose(prof, seed, trial, max_joint_deg);
      Evaluated e = evaluateHand(prof, topo, pose);
      size_t bad = 0, bad_off_knuckle = 0, knuckle_vertices = 0;
      double min_bad_bend = 1e9, max_good_bend = 0;
      std::ostringstream first;
      for (int p = 0; p < int(topo.patches.size()); ++p) {
        const int slot = topo.patches[size_t(p)].slot;
        if (slot >= HS_PALM_BACK) continue; // the palm sheet: see the knuckle and palm tests
        int chain = slot / 12, local = slot % 12, b = local / 2;
        if (local >= 8) continue; // caps
        bool upper = local % 2 == 0;
        const HsBone& bone = e.sk.bone[chain * 4 + b];
        E3 start = v3(bone.start), d = v3(bone.d);
        for (size_t v = 0; v < per_patch; ++v) {
          int a = int(v) / g;
          // Joined rows: the bone's start row (upper a = 0, bottom a = T) meets bone b - 1,
          // its end row (upper a = T, bottom a = 0) meets bone b + 1.
          bool at_start = upper ? a == 0 : a == tess, at_end = upper ? a == tess : a == 0;
          int other = at_start && b > 0 ? b - 1 : at_end && b < 3 ? b + 1 : -1;
          double bend = other < 0 ? 0.0 : bendDeg(bone, e.sk.bone[chain * 4 + other]);
          size_t idx = (size_t(p) * per_patch + v) * 3;
          E3 x = load(&e.pos[idx]), n = load(&e.nrm[idx]);
          double s = std::max(0.0, std::min(double(bone.length), dot(x - start, d)));
          E3 radial = x - (start + s * d);
          if (other >= 0) knuckle_vertices++;
          if (dot(n, radial) > 0) {
            if (other >= 0) max_good_bend = std::max(max_good_bend, bend);
            continue;
          }
          if (other < 0)
            bad_off_knuckle++;
          else
            min_bad_bend = std::min(min_bad_bend, bend);
          if (bad++ < 3)
            first << "\n  patch " << p << " (" << topo.patches[size_t(p)].bone << " "
                  << topo.patches[size_t(p)].side << ") row " << a << " col " << int(v) % g
                  << (other >= 0 ? " [joined row, knuckle bend " + std::to_string(bend) + " deg]"
                                 : " [not a joined row]")
                  << ": x " << str(x) << " n " << str(n) << " radial " << str(radial)
                  << " |radial| " << norm(radial);
        }
      }
      EXPECT_EQ(bad, 0u) << name << " trial " << trial << ": " << bad << " inward normals, of them "
                         << bad_off_knuckle
                         << " off the joined knuckle rows; smallest knuckle bend with an inward "
                            "normal "
                         << min_bad_bend << " deg (largest bend with all normals out there "
                         << max_good_bend << " deg; " << knuckle_vertices
                         << " knuckle-row vertices); joint angles "
                         << (max_joint_deg < 180
                                 ? "within +-" + std::to_string(max_joint_deg) + " deg"
                                 : std::string("up to the profile's limits"))
                         << first.str();
    }
  }
}

// Moderate poses (every joint angle within +-40 deg): the orientation convention.
TEST(Evaluator, TubeNormalsPointAwayFromBoneAxis) {
  checkTubeNormals(40.0, 25, 31);
}

// The whole range of the default profile's joint limits: its ball joints (kernels/hand_model.h
// hs_join_ball) keep every knuckle round at any bend.
TEST(Evaluator, TubeNormalsPointAwayFromBoneAxisFullLimits) {
  checkTubeNormals(1e9, 40, 31, {"default", "tubes"});
}

// The paper profile over its whole range: strongly bent knuckles (from about 74 deg) are where
// the MODEL section 6 midpoint join cuts the corner so deeply that the back surface passes the
// joint centre. Disabled: a property of the paper's join rule with thick bones, which the
// `paper` profile keeps exactly (README, "Known limitations"); it stays as the measurement.
TEST(Evaluator, DISABLED_PaperTubeNormalsPointAwayFromBoneAxisFullLimits) {
  checkTubeNormals(1e9, 8, 31, {"paper"});
}

TEST(Evaluator, CapApexIsTheControlPointWithAxialNormal) {
  const int tess = 8;
  for (const char* name : {"default", "paper", "tubes"}) {
    hs::HandProfile prof = hs::loadProfile(name);
    hs::Topology topo = hs::buildTopology(tess, prof.rig);
    const int g = topo.grid;
    for (int trial = 0; trial < 5; ++trial) {
      std::vector<float> pose = trial == 0 ? std::vector<float>(prof.rest.begin(), prof.rest.end())
                                           : randomPose(prof, 41, trial);
      Evaluated e = evaluateHand(prof, topo, pose);
      for (int p = 0; p < int(topo.patches.size()); ++p) {
        const int slot = hs_first_half_slot(topo.patches[size_t(p)].slot); // halves as the first
        const bool dome = slot >= HS_PALM_DOME;
        int chain = slot / 12, local = slot % 12;
        if (!dome && (slot >= HS_PALM_BACK || local < 8)) {
          EXPECT_EQ(topo.patches[size_t(p)].collapse, HS_COLLAPSE_NONE) << p;
          continue;
        }
        int collapse = topo.patches[size_t(p)].collapse;
        ASSERT_NE(collapse, HS_COLLAPSE_NONE) << p;
        int apex_j = collapse == HS_COLLAPSE_V0 ? 0 : 3, apex_row = apex_j == 0 ? 0 : tess;
        const float* c = &e.ctrl[size_t(topo.patches[size_t(p)].slot) * 64];
        // The collapsed control row really is one point.
        for (int i = 0; i < 4; ++i)
          for (int k = 0; k < 3; ++k)
            EXPECT_EQ(c[(i * 4 + apex_j) * 4 + k], c[apex_j * 4 + k]) << name << " patch " << p;
        // Tip caps face along the distal bone, wrist caps back along the fixed bone, the
        // forearm's end dome along the hand's +z (toward the elbow).
        bool tip = !dome && local < 10;
        const HsBone& bone = e.sk.bone[dome ? 0 : chain * 4 + (tip ? 3 : 0)];
        E3 axis = dome ? v3(e.sk.axis_z) : tip ? v3(bone.d) : -1.0 * v3(bone.d);
        std::vector<float> all_pos(size_t(g) * g * 3), all_nrm(size_t(g) * g * 3);
        hs::evaluatePatch(all_pos.data(), all_nrm.data(), topo, c, p);
        for (int k = 0; k < g; ++k) {
          size_t idx = (size_t(apex_row) * g + size_t(k)) * 3;
          std::string what = std::string(name) + " trial " + std::to_string(trial) + " patch " +
                             std::to_string(p) + " (" + topo.patches[size_t(p)].bone + " " +
                             topo.patches[size_t(p)].side + ") u column " + std::to_string(k);
          for (int comp = 0; comp < 3; ++comp)
            EXPECT_EQ(all_pos[idx + size_t(comp)], c[apex_j * 4 + comp]) << what;
          E3 n = load(&all_nrm[idx]);
          EXPECT_LT(norm(n - axis), 1e-3) << what << ": n " << str(n) << " axis " << str(axis);
          // The same vertex from the surfaces of the whole hand.
          size_t hand_idx = (size_t(p) * g * g + size_t(apex_row) * g + size_t(k)) * 3;
          for (int comp = 0; comp < 3; ++comp)
            EXPECT_EQ(e.pos[hand_idx + size_t(comp)], all_pos[idx + size_t(comp)]) << what;
        }
      }
    }
  }
}

} // namespace
