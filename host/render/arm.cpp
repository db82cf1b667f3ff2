// handsynth: the long arm of the views (host/render/arm.h).
#include "host/render/arm.h"

#include "host/util/error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <tuple>

namespace hs {

const std::vector<std::string>& armNames() {
  static const std::vector<std::string> names = {"auto", "stub", "long"};
  return names;
}

ArmKind parseArm(const std::string& name) {
  const std::vector<std::string>& names = armNames();
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return ArmKind(i);
  throw Error("--arm: unknown arm '" + name + "' (auto, stub, long)");
}

ArmKind resolveArm(ArmKind kind, bool sampled_cameras, bool has_forearm) {
  if (kind != ArmKind::kAuto) return kind;
  return sampled_cameras && has_forearm ? ArmKind::kLong : ArmKind::kStub;
}

namespace {

bool inSlots(int slot, int first) {
  return slot >= first && slot < first + 8;
}

} // namespace

ArmModel makeArmModel(const Topology& topo, const float* positions) {
  ArmModel m;
  m.mesh_vertices = topo.vertex_count;
  const size_t g = size_t(topo.grid), per_patch = g * g;
  // Each forearm patch's boundary side farthest along +z is its part of the end ring (the
  // forearm is rigid along +z from the wrist; the dome starts there).
  std::vector<uint32_t> ring;
  int part = -1;
  for (size_t p = 0; p < topo.patches.size(); ++p) {
    if (!inSlots(topo.patches[p].slot, HS_FOREARM)) continue;
    part = topo.patches[p].part;
    const uint32_t base = uint32_t(p * per_patch);
    auto vertex = [&](size_t a, size_t b) { return base + uint32_t(a * g + b); };
    std::vector<uint32_t> sides[4];
    for (size_t k = 0; k < g; ++k) {
      sides[0].push_back(vertex(0, k));
      sides[1].push_back(vertex(g - 1, k));
      sides[2].push_back(vertex(k, 0));
      sides[3].push_back(vertex(k, g - 1));
    }
    int best = 0;
    double best_z = -1e30;
    for (int s = 0; s < 4; ++s) {
      double z = 0;
      for (uint32_t v : sides[s]) z += positions[size_t(v) * 3 + 2];
      if (z > best_z) best_z = z, best = s;
    }
    ring.insert(ring.end(), sides[best].begin(), sides[best].end());
  }
  if (part < 0)
    throw Error(
        "--arm long: the profile has no forearm (palm.forearm_length 0 or the tubes' palm)");
  // One vertex per position (neighbouring patches share their corners bit for bit), ordered
  // counter-clockwise about +z around the ring's centre.
  std::map<std::tuple<float, float, float>, uint32_t> distinct;
  for (uint32_t v : ring) {
    const float* q = &positions[size_t(v) * 3];
    distinct.emplace(std::make_tuple(q[0], q[1], q[2]), v);
  }
  double cx = 0, cy = 0;
  for (const auto& kv : distinct) cx += std::get<0>(kv.first), cy += std::get<1>(kv.first);
  cx /= double(distinct.size()), cy /= double(distinct.size());
  std::vector<std::pair<double, uint32_t>> by_angle;
  for (const auto& kv : distinct)
    by_angle.push_back(
        {std::atan2(std::get<1>(kv.first) - cy, std::get<0>(kv.first) - cx), kv.second});
  std::sort(by_angle.begin(), by_angle.end());
  for (const auto& av : by_angle) m.ring.push_back(av.second);

  for (size_t p = 0; p < topo.patches.size(); ++p)
    if (inSlots(topo.patches[p].slot, HS_PALM_DOME)) {
      m.dome_vertex = uint32_t(p * per_patch + (g / 2) * g + g / 2);
      break;
    }
  // The hand without its end dome, then the tube and its far cap.
  for (size_t t = 0; t < topo.triangle_count; ++t) {
    const uint32_t* tri = &topo.indices[t * 3];
    if (inSlots(topo.patches[tri[0] / per_patch].slot, HS_PALM_DOME)) continue;
    m.indices.insert(m.indices.end(), tri, tri + 3);
  }
  // Counter-clockwise about +z, so (a, b, b'), (a, b', a') face out; the cap (c, a', b') +z.
  const uint32_t n = uint32_t(m.ring.size()), first = uint32_t(m.mesh_vertices);
  const uint32_t cap = first + uint32_t(kArmRings) * n;
  for (uint32_t s = 0; s + 1 < uint32_t(kArmRings); ++s)
    for (uint32_t k = 0; k < n; ++k) {
      const uint32_t a = first + s * n + k, b = first + s * n + (k + 1) % n;
      const uint32_t a2 = a + n, b2 = b + n;
      const uint32_t tris[2][3] = {{a, b, b2}, {a, b2, a2}};
      for (const auto& tr : tris) m.indices.insert(m.indices.end(), tr, tr + 3);
    }
  const uint32_t last = first + uint32_t(kArmRings - 1) * n;
  for (uint32_t k = 0; k < n; ++k) {
    const uint32_t tri[3] = {cap, last + k, last + (k + 1) % n};
    m.indices.insert(m.indices.end(), tri, tri + 3);
  }
  m.indices_mirrored = m.indices;
  for (size_t t = 0; t < m.indices_mirrored.size(); t += 3)
    std::swap(m.indices_mirrored[t + 1], m.indices_mirrored[t + 2]);
  m.part_ids = topo.part_ids;
  m.part_ids.resize(m.vertexCount(), uint8_t(part));
  return m;
}

void armScene(const ArmModel& m, const float* positions, const float* normals,
              std::vector<float>& scene_positions, std::vector<float>& scene_normals) {
  const size_t n = m.ring.size(), mesh = m.mesh_vertices * 3;
  scene_positions.resize(m.vertexCount() * 3);
  scene_normals.resize(m.vertexCount() * 3);
  std::memcpy(scene_positions.data(), positions, mesh * sizeof(float));
  std::memcpy(scene_normals.data(), normals, mesh * sizeof(float));
  auto at = [](const float* v, uint32_t i) {
    return std::array<double, 3>{v[size_t(i) * 3], v[size_t(i) * 3 + 1], v[size_t(i) * 3 + 2]};
  };
  // The axis: across two ring normals a quarter of the ring apart, toward the dome.
  const auto n0 = at(normals, m.ring[0]), n1 = at(normals, m.ring[n / 4]);
  std::array<double, 3> axis = {n0[1] * n1[2] - n0[2] * n1[1], n0[2] * n1[0] - n0[0] * n1[2],
                                n0[0] * n1[1] - n0[1] * n1[0]};
  const auto dome = at(positions, m.dome_vertex), r0 = at(positions, m.ring[0]);
  const double len = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  const double toward =
      axis[0] * (dome[0] - r0[0]) + axis[1] * (dome[1] - r0[1]) + axis[2] * (dome[2] - r0[2]);
  for (double& c : axis) c *= (toward < 0 ? -1 : 1) / len;
  float* arm_p = scene_positions.data() + mesh;
  float* arm_n = scene_normals.data() + mesh;
  std::array<double, 3> centre = {0, 0, 0};
  for (size_t k = 0; k < n; ++k) {
    const auto p = at(positions, m.ring[k]);
    auto q = at(normals, m.ring[k]);
    const double along = q[0] * axis[0] + q[1] * axis[1] + q[2] * axis[2];
    for (int c = 0; c < 3; ++c) q[size_t(c)] -= along * axis[size_t(c)];
    const double ql = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    for (int r = 0; r < kArmRings; ++r) {
      float* out = arm_p + (size_t(r) * n + k) * 3;
      float* out_n = arm_n + (size_t(r) * n + k) * 3;
      for (size_t c = 0; c < 3; ++c) {
        // The first ring is the forearm's own, bit for bit.
        out[c] =
            r == 0 ? positions[size_t(m.ring[k]) * 3 + c] : float(p[c] + kArmRingMm[r] * axis[c]);
        out_n[c] = float(ql > 0 ? q[c] / ql : 0);
      }
    }
    for (size_t c = 0; c < 3; ++c) centre[c] += p[c] / double(n);
  }
  float* cap = arm_p + size_t(kArmRings) * n * 3;
  float* cap_n = arm_n + size_t(kArmRings) * n * 3;
  for (size_t c = 0; c < 3; ++c)
    cap[c] = float(centre[c] + kArmLengthMm * axis[c]), cap_n[c] = float(axis[c]);
}

} // namespace hs
