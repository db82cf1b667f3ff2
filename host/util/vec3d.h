// handsynth: double-precision 3-vectors for the host's own geometry (the palm sheet's
// construction, the penetration measure, the mesh audit), and the solid angle of a triangle.
// The kernels' float math is kernels/hs_vec.h; this is the host's double counterpart.
#pragma once

#include <cmath>

namespace hs {

struct Vec3d {
  double x, y, z;
};
inline Vec3d operator+(Vec3d a, Vec3d b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline Vec3d operator-(Vec3d a, Vec3d b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline Vec3d operator*(double s, Vec3d a) {
  return {s * a.x, s * a.y, s * a.z};
}
inline Vec3d operator*(Vec3d a, double s) {
  return {a.x * s, a.y * s, a.z * s};
}
inline double dot(Vec3d a, Vec3d b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline Vec3d cross(Vec3d a, Vec3d b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(Vec3d a) {
  return std::sqrt(dot(a, a));
}

// Solid angle of triangle abc seen from p (Van Oosterom and Strackee 1983), signed by the
// winding: positive when abc is counter-clockwise seen from p. Summed over a closed surface
// and divided by 4 pi it is the generalized winding number about p.
inline double solidAngle(Vec3d p, Vec3d a, Vec3d b, Vec3d c) {
  const Vec3d x = a - p, y = b - p, z = c - p;
  const double lx = norm(x), ly = norm(y), lz = norm(z);
  const double num = dot(x, cross(y, z));
  const double den = lx * ly * lz + dot(x, y) * lz + dot(y, z) * lx + dot(z, x) * ly;
  return 2.0 * std::atan2(num, den);
}

} // namespace hs
