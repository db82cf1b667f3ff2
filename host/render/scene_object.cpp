#include "host/render/scene_object.h"

#include "host/render/background.h"
#include "host/util/error.h"
#include "host/util/names.h"
#include "host/util/random.h"
#include "host/util/vec3d.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hs {

namespace {

using V3 = Vec3d;
constexpr double kPi = 3.14159265358979323846;

// Streams of one pose's object draws (counters seeded by (seed, pose)).
enum Stream : uint64_t {
  kKind = 0,
  kPlace = 1,
  kSide = 2,
  kSize0 = 3, // 3, 4, 5
  kRot0 = 6,  // 6, 7, 8
  kClear = 9,
};

uint64_t objectKey(uint64_t seed, size_t pose) {
  return viewKey(seed, 0x6f626a6563747331ull, pose, 0); // "objects1"
}

double lerp(double a, double b, double u) {
  return a + (b - a) * u;
}

V3 normalized(V3 a) {
  return a * (1.0 / norm(a));
}

V3 joint(const float* joints, int k) {
  return {joints[3 * k], joints[3 * k + 1], joints[3 * k + 2]};
}

// A uniform rotation from three uniforms (Shoemake's unit quaternion), row-major.
void uniformRotation(double u1, double u2, double u3, double* r) {
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  const double w = a * std::sin(2 * kPi * u2), x = a * std::cos(2 * kPi * u2);
  const double y = b * std::sin(2 * kPi * u3), z = b * std::cos(2 * kPi * u3);
  const double m[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                       2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                       2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
  std::copy(m, m + 9, r);
}

// Object space -> hand space and back.
V3 toHand(const SceneObject& o, V3 p) {
  const double* r = o.rotation;
  return {o.centre[0] + r[0] * p.x + r[1] * p.y + r[2] * p.z,
          o.centre[1] + r[3] * p.x + r[4] * p.y + r[5] * p.z,
          o.centre[2] + r[6] * p.x + r[7] * p.y + r[8] * p.z};
}
V3 rotateToHand(const SceneObject& o, V3 n) {
  const double* r = o.rotation;
  return {r[0] * n.x + r[1] * n.y + r[2] * n.z, r[3] * n.x + r[4] * n.y + r[5] * n.z,
          r[6] * n.x + r[7] * n.y + r[8] * n.z};
}
V3 toObject(const SceneObject& o, const double p[3]) {
  const double* r = o.rotation;
  const V3 d = {p[0] - o.centre[0], p[1] - o.centre[1], p[2] - o.centre[2]};
  return {r[0] * d.x + r[3] * d.y + r[6] * d.z, r[1] * d.x + r[4] * d.y + r[7] * d.z,
          r[2] * d.x + r[5] * d.y + r[8] * d.z};
}

// The largest distance from the object's centre to its surface.
double boundingRadius(const SceneObject& o) {
  const double* s = o.size;
  switch (o.kind) {
  case ObjectKind::kSphere:
    return s[0];
  case ObjectKind::kCylinder:
    return std::hypot(s[0], s[1]);
  case ObjectKind::kBox:
    return std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
  case ObjectKind::kCapsule:
    return s[0] + s[1];
  default:
    return 0;
  }
}

// ---- Meshes (object space) ------------------------------------------------------------------

struct MeshBuilder {
  ObjectMesh& out;
  const SceneObject& object;
  uint32_t add(V3 p, V3 n) {
    const V3 q = toHand(object, p), m = rotateToHand(object, n);
    out.positions.insert(out.positions.end(), {float(q.x), float(q.y), float(q.z)});
    out.normals.insert(out.normals.end(), {float(m.x), float(m.y), float(m.z)});
    return uint32_t(out.positions.size() / 3 - 1);
  }
  void quad(uint32_t a, uint32_t b, uint32_t c, uint32_t d) { // counter-clockwise a b c d
    out.indices.insert(out.indices.end(), {a, b, c, a, c, d});
  }
};

constexpr int kAround = 48; // segments about an axis
constexpr int kRings = 24;  // latitude bands of a sphere (even: a capsule splits at the equator)

// A sphere of radius r whose upper half (z >= 0) is moved +h along z and lower half -h (h = 0:
// a sphere; h > 0: a capsule, the equator ring doubled and joined by the cylinder between).
void roundMesh(MeshBuilder& m, double r, double h) {
  const uint32_t top = m.add({0, 0, r + h}, {0, 0, 1});
  std::vector<std::vector<uint32_t>> ring;
  for (int i = 1; i < kRings; ++i) {
    const double theta = kPi * i / kRings; // from +z
    for (int copy = 0; copy < (i == kRings / 2 && h > 0 ? 2 : 1); ++copy) {
      const double shift = (i < kRings / 2 || (i == kRings / 2 && copy == 0)) ? h : -h;
      std::vector<uint32_t> row;
      for (int k = 0; k < kAround; ++k) {
        const double phi = 2 * kPi * k / kAround;
        const V3 n = {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                      std::cos(theta)};
        row.push_back(m.add(V3{r * n.x, r * n.y, r * n.z + shift}, n));
      }
      ring.push_back(row);
    }
  }
  const uint32_t bottom = m.add({0, 0, -r - h}, {0, 0, -1});
  for (int k = 0; k < kAround; ++k) {
    const int l = (k + 1) % kAround;
    m.out.indices.insert(m.out.indices.end(), {top, ring.front()[k], ring.front()[l]});
    m.out.indices.insert(m.out.indices.end(), {bottom, ring.back()[l], ring.back()[k]});
    for (size_t i = 0; i + 1 < ring.size(); ++i)
      m.quad(ring[i][k], ring[i + 1][k], ring[i + 1][l], ring[i][l]);
  }
}

void cylinderMesh(MeshBuilder& m, double r, double h) {
  std::vector<uint32_t> side_top, side_bottom, cap_top, cap_bottom;
  for (int k = 0; k < kAround; ++k) {
    const double phi = 2 * kPi * k / kAround;
    const V3 n = {std::cos(phi), std::sin(phi), 0};
    side_top.push_back(m.add({r * n.x, r * n.y, h}, n));
    side_bottom.push_back(m.add({r * n.x, r * n.y, -h}, n));
    cap_top.push_back(m.add({r * n.x, r * n.y, h}, {0, 0, 1}));
    cap_bottom.push_back(m.add({r * n.x, r * n.y, -h}, {0, 0, -1}));
  }
  const uint32_t ct = m.add({0, 0, h}, {0, 0, 1}), cb = m.add({0, 0, -h}, {0, 0, -1});
  for (int k = 0; k < kAround; ++k) {
    const int l = (k + 1) % kAround;
    m.quad(side_bottom[k], side_bottom[l], side_top[l], side_top[k]);
    m.out.indices.insert(m.out.indices.end(), {ct, cap_top[k], cap_top[l]});
    m.out.indices.insert(m.out.indices.end(), {cb, cap_bottom[l], cap_bottom[k]});
  }
}

void boxMesh(MeshBuilder& m, const double* b) {
  constexpr int kSteps = 4; // quads per face side
  for (int axis = 0; axis < 3; ++axis)
    for (int sign = -1; sign <= 1; sign += 2) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3; // (u, v, axis) right-handed
      double n[3] = {0, 0, 0};
      n[axis] = sign;
      std::vector<uint32_t> grid;
      for (int j = 0; j <= kSteps; ++j)
        for (int i = 0; i <= kSteps; ++i) {
          double p[3];
          p[axis] = sign * b[axis];
          p[u] = b[u] * (2.0 * i / kSteps - 1);
          p[v] = b[v] * (2.0 * j / kSteps - 1);
          grid.push_back(m.add({p[0], p[1], p[2]}, {n[0], n[1], n[2]}));
        }
      for (int j = 0; j < kSteps; ++j)
        for (int i = 0; i < kSteps; ++i) {
          const uint32_t a = grid[size_t(j * (kSteps + 1) + i)], c = a + kSteps + 2;
          const uint32_t bb = a + 1, d = a + kSteps + 1;
          // u x v = +axis: counter-clockwise about +axis is a, b, c, d; the -axis face reversed.
          if (sign > 0)
            m.quad(a, bb, c, d);
          else
            m.quad(a, d, c, bb);
        }
    }
}

} // namespace

const std::vector<std::string>& objectKindNames() {
  static const std::vector<std::string> names = {"none", "sphere",  "cylinder",
                                                 "box",  "capsule", "mixed"};
  return names;
}

ObjectKind parseObjectKind(const std::string& name) {
  if (const int i = findName(objectKindNames(), name); i >= 0) return ObjectKind(i);
  throw Error("unknown object '" + name + "' (" + joinNames(objectKindNames()) + ")");
}

const std::vector<std::string>& objectPlacementNames() {
  static const std::vector<std::string> names = {"palm", "front", "side"};
  return names;
}

uint32_t objectPartId() {
  return backgroundPartId() + 1;
}

double SceneObject::signedDistance(const double p_hand[3]) const {
  const V3 p = toObject(*this, p_hand);
  const double* s = size;
  switch (kind) {
  case ObjectKind::kSphere:
    return norm(p) - s[0];
  case ObjectKind::kCapsule: {
    const double z = std::clamp(p.z, -s[1], s[1]);
    return norm(V3{p.x, p.y, p.z - z}) - s[0];
  }
  case ObjectKind::kCylinder: {
    const double dx = std::hypot(p.x, p.y) - s[0], dz = std::fabs(p.z) - s[1];
    return std::min(std::max(dx, dz), 0.0) + std::hypot(std::max(dx, 0.0), std::max(dz, 0.0));
  }
  case ObjectKind::kBox: {
    const double q[3] = {std::fabs(p.x) - s[0], std::fabs(p.y) - s[1], std::fabs(p.z) - s[2]};
    const double out = std::sqrt(std::max(q[0], 0.0) * std::max(q[0], 0.0) +
                                 std::max(q[1], 0.0) * std::max(q[1], 0.0) +
                                 std::max(q[2], 0.0) * std::max(q[2], 0.0));
    return out + std::min(std::max({q[0], q[1], q[2]}), 0.0);
  }
  default:
    return std::numeric_limits<double>::infinity();
  }
}

SceneObject SceneObject::mirrored() const {
  // x -> -x on both sides of the rotation: M R M with M = diag(-1, 1, 1), and the object's own
  // x mirrored too (every primitive is symmetric in its x): R' = M R M keeps det R' = +1.
  SceneObject m = *this;
  m.centre[0] = -centre[0];
  for (int c = 0; c < 5; ++c) m.contact[c][0] = -contact[c][0];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      m.rotation[3 * i + j] = rotation[3 * i + j] * ((i == 0) != (j == 0) ? -1.0 : 1.0);
  return m;
}

SceneObject placeObject(ObjectKind kind, uint64_t seed, size_t pose, const float* hand,
                        size_t vertex_count, const float* joints, bool grasp) {
  SceneObject o;
  if (kind == ObjectKind::kNone) return o;
  const uint64_t key = objectKey(seed, pose);
  auto u = [&](uint64_t stream) { return uniform01(key, 0, stream); };
  if (kind == ObjectKind::kMixed)
    kind = ObjectKind(int(ObjectKind::kSphere) + std::min(3, int(u(kKind) * 4)));
  o.kind = kind;
  double* s = o.size;
  switch (kind) {
  case ObjectKind::kSphere:
    s[0] = lerp(20, 45, u(kSize0));
    break;
  case ObjectKind::kCylinder:
    s[0] = lerp(15, 40, u(kSize0)), s[1] = lerp(30, 90, u(kSize0 + 1));
    break;
  case ObjectKind::kBox:
    for (int k = 0; k < 3; ++k) s[k] = lerp(15, 60, u(kSize0 + uint64_t(k)));
    break;
  default: // capsule
    s[0] = lerp(12, 30, u(kSize0)), s[1] = lerp(20, 70, u(kSize0 + 1));
    break;
  }
  uniformRotation(u(kRot0), u(kRot0 + 1), u(kRot0 + 2), o.rotation);
  o.placement = grasp ? ObjectPlacement::kPalm : ObjectPlacement(std::min(2, int(u(kPlace) * 3)));

  // The palm's frame from the keypoints (MediaPipe: 0 wrist, 5 index MCP, 9 middle MCP, 13 ring
  // MCP, 17 little MCP): its centre, its palmar normal (the back of a right hand at rest is +y),
  // and the radial direction (toward the index).
  const V3 w = joint(joints, 0), i5 = joint(joints, 5), m9 = joint(joints, 9);
  const V3 r13 = joint(joints, 13), l17 = joint(joints, 17);
  const V3 centre = (w + i5 + m9 + r13 + l17) * 0.2;
  const V3 palmar = normalized(cross(i5 - w, l17 - w));
  const V3 radial = normalized(i5 - l17);
  V3 dir = palmar;
  double lo = 0, hi = grasp ? 1 : 2;
  if (o.placement == ObjectPlacement::kFront) lo = 10, hi = 60;
  if (o.placement == ObjectPlacement::kSide) {
    lo = 5, hi = 40;
    dir = u(kSide) < 0.5 ? radial : radial * -1.0;
  }
  o.clearance_mm = lerp(lo, hi, u(kClear));

  // From far out along dir, toward the palm's centre (inside the hand), until the object's
  // surface is clearance_mm from the nearest hand vertex. A step of (nearest - clearance) never
  // passes the clearance (the distance is 1-Lipschitz), so the nearest distance falls to it from
  // above.
  double t = boundingRadius(o) + 300;
  auto nearest = [&](double at) {
    const V3 c = centre + dir * at;
    o.centre[0] = c.x, o.centre[1] = c.y, o.centre[2] = c.z;
    double d = std::numeric_limits<double>::infinity();
    for (size_t v = 0; v < vertex_count; ++v) {
      const double p[3] = {hand[3 * v], hand[3 * v + 1], hand[3 * v + 2]};
      d = std::min(d, o.signedDistance(p));
    }
    return d;
  };
  for (int iter = 0; iter < 200; ++iter) {
    const double gap = nearest(t) - o.clearance_mm;
    if (gap < 0.01) break;
    t -= gap;
  }
  nearest(t);
  return o;
}

void objectMesh(const SceneObject& object, ObjectMesh& out) {
  out.positions.clear();
  out.normals.clear();
  out.indices.clear();
  MeshBuilder m{out, object};
  const double* s = object.size;
  switch (object.kind) {
  case ObjectKind::kSphere:
    roundMesh(m, s[0], 0);
    break;
  case ObjectKind::kCapsule:
    roundMesh(m, s[0], s[1]);
    break;
  case ObjectKind::kCylinder:
    cylinderMesh(m, s[0], s[1]);
    break;
  case ObjectKind::kBox:
    boxMesh(m, s);
    break;
  default:
    break;
  }
}

} // namespace hs
