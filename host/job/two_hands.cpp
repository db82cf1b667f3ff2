#include "host/job/two_hands.h"

#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"
#include "host/util/random.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

namespace hs {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

struct M3 {
  double m[3][3];
};
M3 mul(const M3& a, const M3& b) {
  M3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r.m[i][j] += a.m[i][k] * b.m[k][j];
  return r;
}
std::array<double, 3> transform(const M3& a, const std::array<double, 3>& v) {
  std::array<double, 3> r{};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) r[size_t(i)] += a.m[i][k] * v[size_t(k)];
  return r;
}
M3 rotX(double t) {
  return {{{1, 0, 0}, {0, std::cos(t), -std::sin(t)}, {0, std::sin(t), std::cos(t)}}};
}
M3 rotY(double t) {
  return {{{std::cos(t), 0, std::sin(t)}, {0, 1, 0}, {-std::sin(t), 0, std::cos(t)}}};
}
M3 rotZ(double t) {
  return {{{std::cos(t), -std::sin(t), 0}, {std::sin(t), std::cos(t), 0}, {0, 0, 1}}};
}
// The global rotation of a pose (hs_global_rotate: x, then y, then z): Rz Ry Rx, radians.
M3 euler(double rx, double ry, double rz) {
  return mul(rotZ(rz), mul(rotY(ry), rotX(rx)));
}
// Its inverse: the angles (radians) of R = Rz Ry Rx.
void anglesOf(const M3& r, double& rx, double& ry, double& rz) {
  ry = std::asin(std::clamp(-r.m[2][0], -1.0, 1.0));
  rx = std::atan2(r.m[2][1], r.m[2][2]);
  rz = std::atan2(r.m[1][0], r.m[0][0]);
}
M3 mirrorConj(const M3& r) { // Mx R Mx, Mx = diag(-1, 1, 1)
  M3 o = r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if ((i == 0) != (j == 0)) o.m[i][j] = -o.m[i][j];
  return o;
}

double lerp(double a, double b, double u) {
  return a + (b - a) * u;
}

// Streams of one attempt's arrangement.
enum Stream : uint64_t { kKind = 0, kDistance = 1, kTurn = 2, kJitter0 = 3 /* .. 8 */ };

} // namespace

const std::vector<std::string>& handArrangementNames() {
  static const std::vector<std::string> names = {"facing", "stacked", "side", "crossing", "file"};
  return names;
}

struct SecondHands::Impl {
  HandProfile profile;
  uint64_t seed = 0;
  double allowance = 1.0;
  int attempts = 32;
  std::unique_ptr<PoseSampler> prior; // the second hand's articulation
  SharedTopology topo;                // kPenetrationTess
  PenetrationModel full, cross;       // both hands' parts; only the pairs across the hands
  int parts = 0, bodies = 0;          // per hand

  // Both hands' positions at kPenetrationTess: the first's, then the second's mirrored.
  std::vector<float> positions(const float* first, const HsRig& first_rig,
                               const float* second) const {
    const PosedBatch a = posedMesh(first_rig, *topo, first);
    const PosedBatch b = posedMesh(profile, *topo, second);
    std::vector<float> out(a.positions);
    out.insert(out.end(), b.positions.begin(), b.positions.end());
    for (size_t v = a.positions.size() / 3; v < out.size() / 3; ++v) out[3 * v] = -out[3 * v];
    return out;
  }
};

SecondHands::SecondHands(const HandProfile& profile, uint64_t seed, PenetrationCheck check,
                         int tess, double max_penetration_mm, int attempts)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.profile = profile;
  m.seed = seed;
  m.allowance = max_penetration_mm;
  m.attempts = attempts;
  SamplerOptions o;
  o.mode = SampleMode::kPrior;
  o.seed = splitmix64(seed ^ 0x7365636f6e64ull); // "second"
  o.count = size_t(1) << 40;
  o.rotation_deg = 0;
  o.translation_mm = 0;
  m.prior = std::make_unique<PoseSampler>(profile, o, std::move(check));
  m.topo = buildSharedTopology(tess, profile.rig);
  const Topology& t = *m.topo;
  // The model of both hands, built from a reference pose with the second hand 2 m away (no
  // vertex of one at a position of the other: welding stays within each hand).
  std::vector<float> rest = m.positions(profile.rest.data(), profile.rig, profile.rest.data());
  for (size_t v = t.vertex_count; v < 2 * t.vertex_count; ++v) rest[3 * v] += 2000.0f;
  std::vector<uint32_t> indices(t.indices);
  for (uint32_t i : t.indices_mirrored) indices.push_back(uint32_t(t.vertex_count) + i);
  m.parts = int(partNames().size());
  m.bodies = kNumBodies;
  std::vector<uint8_t> vertex_part(2 * t.vertex_count);
  std::vector<int> part_body(size_t(2 * m.parts), -1);
  const size_t per_patch = size_t(t.grid) * size_t(t.grid);
  for (size_t v = 0; v < t.vertex_count; ++v) {
    const PatchInfo& patch = t.patches[v / per_patch];
    const int q = penetrationPart(patch);
    vertex_part[v] = uint8_t(q);
    vertex_part[t.vertex_count + v] = uint8_t(q + m.parts);
    part_body[size_t(q)] = patch.body;
    part_body[size_t(q + m.parts)] = patch.body + m.bodies;
  }
  m.full = makePenetrationModel(rest.data(), 2 * t.vertex_count, indices.data(), indices.size() / 3,
                                vertex_part.data(), 2 * m.parts, part_body.data());
  m.cross = m.full;
  const size_t n = size_t(2 * m.parts);
  for (size_t a = 0; a < n; ++a)
    for (size_t b = 0; b < n; ++b)
      if ((a < size_t(m.parts)) == (b < size_t(m.parts))) m.cross.candidates[a * n + b].clear();
}

SecondHands::~SecondHands() = default;

Penetration SecondHands::measure(const float* first, const HsRig& first_rig,
                                 const float* second) const {
  const std::vector<float> p = impl_->positions(first, first_rig, second);
  return measurePenetration(impl_->full, p.data());
}

SecondHand SecondHands::given(const float* second, const float* first,
                              const HsRig& first_rig) const {
  SecondHand h;
  std::copy(second, second + kNumDofs, h.dofs);
  h.arrangement = HandArrangement::kFile;
  const std::vector<float> p = impl_->positions(first, first_rig, h.dofs);
  h.penetration_mm = measurePenetration(impl_->cross, p.data()).depth_mm;
  h.unresolved = h.penetration_mm > impl_->allowance;
  return h;
}

SecondHand SecondHands::draw(size_t index, const float* first, const HsRig& first_rig) const {
  const Impl& m = *impl_;
  // The first hand's global motion: rotation R1 and translation t1.
  const M3 r1 = euler(first[HS_DOF_ROT_X] * kDeg, first[HS_DOF_ROT_X + 1] * kDeg,
                      first[HS_DOF_ROT_X + 2] * kDeg);
  const std::array<double, 3> t1 = {first[HS_DOF_T_X], first[HS_DOF_T_X + 1],
                                    first[HS_DOF_T_X + 2]};
  // The palm's centre at rest, about which the arrangements turn the second hand.
  const std::array<double, 3> c0 = {0, 0, -60};
  SecondHand best;
  double best_depth = std::numeric_limits<double>::infinity();
  for (int attempt = 0; attempt < m.attempts; ++attempt) {
    SecondHand h;
    m.prior->draw(index * size_t(m.attempts) + size_t(attempt), h.dofs);
    const uint64_t key = viewKey(m.seed, 0x68616e6473327631ull, index, uint64_t(attempt));
    auto u = [&](uint64_t stream) { return uniform01(key, 0, stream); };
    // The arrangement is the pose's, whatever the attempt (each 1/4 of the poses); an attempt
    // redraws the articulation, distances, turns and jitter.
    h.arrangement = HandArrangement(std::min(
        3, int(uniform01(viewKey(m.seed, 0x68616e6473327631ull, index, 0), 0, kKind) * 4)));
    // The arrangement (A, a) applied to the mirror image of the rest hand, about c0.
    M3 a_rot;
    std::array<double, 3> offset{0, 0, 0};
    switch (h.arrangement) {
    case HandArrangement::kFacing:
      a_rot = rotZ(kPi);
      offset[1] = -lerp(70, 120, u(kDistance));
      break;
    case HandArrangement::kStacked:
      a_rot = rotY(lerp(-40, 40, u(kTurn)) * kDeg);
      offset[1] = lerp(40, 70, u(kDistance));
      break;
    case HandArrangement::kSide:
      a_rot = rotY(0);
      offset[0] = lerp(95, 140, u(kDistance));
      break;
    default: // crossing
      a_rot = rotY(lerp(70, 110, u(kTurn)) * kDeg * (u(kTurn + 100) < 0.5 ? 1 : -1));
      offset[1] = -lerp(50, 100, u(kDistance));
      break;
    }
    const M3 jitter =
        euler(lerp(-15, 15, u(kJitter0)) * kDeg, lerp(-15, 15, u(kJitter0 + 1)) * kDeg,
              lerp(-15, 15, u(kJitter0 + 2)) * kDeg);
    a_rot = mul(jitter, a_rot);
    for (int k = 0; k < 3; ++k) offset[size_t(k)] += lerp(-15, 15, u(kJitter0 + 3 + uint64_t(k)));
    const std::array<double, 3> ac = transform(a_rot, c0);
    std::array<double, 3> a_t;
    for (int k = 0; k < 3; ++k) a_t[size_t(k)] = c0[size_t(k)] - ac[size_t(k)] + offset[size_t(k)];
    // In the scene: W = R1 A, w = R1 a + t1; the DOFs of its right-hand mirror image:
    // R = Mx W Mx, t = Mx w.
    const M3 w_rot = mul(r1, a_rot);
    const std::array<double, 3> ra = transform(r1, a_t);
    const M3 r = mirrorConj(w_rot);
    double rx, ry, rz;
    anglesOf(r, rx, ry, rz);
    h.dofs[HS_DOF_ROT_X] = float(rx / kDeg);
    h.dofs[HS_DOF_ROT_X + 1] = float(ry / kDeg);
    h.dofs[HS_DOF_ROT_X + 2] = float(rz / kDeg);
    h.dofs[HS_DOF_T_X] = float(-(ra[0] + t1[0]));
    h.dofs[HS_DOF_T_X + 1] = float(ra[1] + t1[1]);
    h.dofs[HS_DOF_T_X + 2] = float(ra[2] + t1[2]);
    const std::vector<float> p = m.positions(first, first_rig, h.dofs);
    h.penetration_mm = measurePenetration(m.cross, p.data()).depth_mm;
    h.attempts = attempt + 1;
    if (h.penetration_mm <= m.allowance) return h;
    if (h.penetration_mm < best_depth) best = h, best_depth = h.penetration_mm;
  }
  best.attempts = m.attempts;
  best.unresolved = true;
  return best;
}

} // namespace hs
