#include "host/render/background.h"

#include "host/model/topology.h"
#include "host/util/error.h"
#include "host/util/names.h"
#include "host/util/random.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace hs {

namespace {

constexpr double kPi = 3.14159265358979323846;
enum Stream : uint64_t { kGap = 0, kTilt = 1, kAxis = 2, kElevation = 3 };

uint64_t backgroundKey(uint64_t seed, size_t pose, size_t view) {
  return viewKey(seed, 0x6261636b67726e64ull, pose, view); // "backgrnd"
}

double lerp(double a, double b, double u) {
  return a + (b - a) * u;
}

} // namespace

const std::vector<std::string>& backgroundNames() {
  static const std::vector<std::string> names = {"none", "plane", "wall", "table"};
  return names;
}

BackgroundKind parseBackground(const std::string& name) {
  if (const int i = findName(backgroundNames(), name); i >= 0) return BackgroundKind(i);
  throw Error("unknown background '" + name + "' (" + joinNames(backgroundNames()) + ")");
}

uint32_t backgroundPartId() {
  return uint32_t(partNames().size());
}

BackgroundPlane placeBackground(BackgroundKind kind, uint64_t seed, size_t pose, size_t view,
                                const Camera& cam, const float* positions, size_t vertex_count) {
  BackgroundPlane plane;
  if (kind == BackgroundKind::kNone || vertex_count == 0) return plane;
  const uint64_t key = backgroundKey(seed, pose, view);
  auto u = [&](Stream s) { return uniform01(key, 0, s); };
  double n[3] = {0, 0, -1}; // toward the camera
  double gap = 150;
  if (kind == BackgroundKind::kWall) {
    gap = lerp(50, 400, u(kGap));
    // (0, 0, -1) turned by `tilt` about the image-plane axis (cos axis, sin axis, 0).
    const double tilt = lerp(0, 30, u(kTilt)) * kPi / 180, axis = 2 * kPi * u(kAxis);
    n[0] = -std::sin(tilt) * std::sin(axis);
    n[1] = std::sin(tilt) * std::cos(axis);
    n[2] = -std::cos(tilt);
  } else if (kind == BackgroundKind::kTable) {
    // Up the image (-y) and toward the camera (-z): the camera `e` above the table.
    const double e = lerp(25, 65, u(kElevation)) * kPi / 180;
    gap = lerp(0, 60, u(kGap));
    n[0] = 0, n[1] = -std::cos(e), n[2] = -std::sin(e);
  }
  // `gap` beyond the hand's last point along -n: every point of the hand, and the camera, on
  // the plane's front (so it never passes through or in front of the hand).
  double last = std::numeric_limits<double>::infinity();
  for (size_t v = 0; v < vertex_count; ++v) {
    const double p[3] = {positions[v * 3], positions[v * 3 + 1], positions[v * 3 + 2]};
    const std::array<double, 3> c = cam.toCamera(p);
    last = std::min(last, n[0] * c[0] + n[1] * c[1] + n[2] * c[2]);
  }
  const double offset = last - gap;
  if (!(offset < 0)) return plane; // the camera would be behind it
  plane.kind = kind;
  for (int k = 0; k < 3; ++k) plane.normal[k] = n[k];
  plane.offset_mm = offset;
  return plane;
}

void drawBackground(const BackgroundPlane& plane, const Camera& cam, RasterMaps& maps) {
  if (plane.kind == BackgroundKind::kNone) return;
  const uint32_t part = backgroundPartId();
  const double* n = plane.normal;
  for (int j = 0; j < maps.height; ++j)
    for (int i = 0; i < maps.width; ++i) {
      const double rx = (i + 0.5 - cam.cx) / cam.fx, ry = (j + 0.5 - cam.cy) / cam.fy;
      const double nr = n[0] * rx + n[1] * ry + n[2];
      if (!(nr < 0)) continue; // the ray does not meet the plane's front
      const double z = plane.offset_mm / nr;
      if (!(z > kNearMm && z <= kBackgroundFarMm)) continue;
      const size_t p = size_t(j) * size_t(maps.width) + size_t(i);
      if (!(z < maps.depth[p])) continue;
      maps.depth[p] = float(z);
      for (int k = 0; k < 3; ++k) maps.normal[p * 3 + size_t(k)] = float(n[k]);
      maps.part[p] = part;
    }
}

} // namespace hs
