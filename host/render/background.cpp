#include "host/render/background.h"

#include "host/model/topology.h"
#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/json_read.h"
#include "host/util/names.h"
#include "host/util/random.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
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

BackgroundSpec builtinBackground(BackgroundKind kind) {
  BackgroundSpec s;
  s.kind = kind;
  s.name = backgroundNames()[size_t(kind)];
  auto set = [](double* r, double lo, double hi) { r[0] = lo, r[1] = hi; };
  if (kind == BackgroundKind::kPlane) set(s.gap_mm, 150, 150);
  if (kind == BackgroundKind::kWall) set(s.gap_mm, 50, 400), set(s.tilt_deg, 0, 30);
  if (kind == BackgroundKind::kTable) set(s.gap_mm, 0, 60), set(s.elevation_deg, 25, 65);
  return s;
}

std::string BackgroundSpec::json() const {
  nlohmann::json j;
  j["name"] = name;
  j["rule"] = backgroundNames()[size_t(kind)];
  j["gap_mm"] = {gap_mm[0], gap_mm[1]};
  if (kind == BackgroundKind::kWall) j["tilt_deg"] = {tilt_deg[0], tilt_deg[1]};
  if (kind == BackgroundKind::kTable) j["elevation_deg"] = {elevation_deg[0], elevation_deg[1]};
  return j.dump();
}

BackgroundSpec parseBackgroundJson(const std::string& text, const std::string& origin) {
  const nlohmann::json doc = parseJsonStrict(text, origin);
  auto fail = [&](const std::string& key, const std::string& what) {
    throw Error(origin + ": " + key + ": " + what);
  };
  if (!doc.is_object()) fail("(top level)", "expected an object");
  for (auto it = doc.begin(); it != doc.end(); ++it)
    if (it.key() != "name" && it.key() != "description" && it.key() != "rule" &&
        it.key() != "gap_mm" && it.key() != "tilt_deg" && it.key() != "elevation_deg")
      fail(it.key(), "unknown key (name, description, rule, gap_mm, tilt_deg, elevation_deg)");
  BackgroundSpec s;
  s.origin = origin;
  auto name = doc.find("name");
  if (name == doc.end() || !name->is_string() || name->get<std::string>().empty())
    fail("name", "expected a non-empty string");
  s.name = name->get<std::string>();
  if (auto d = doc.find("description"); d != doc.end() && !d->is_string())
    fail("description", "expected a string");
  auto rule = doc.find("rule");
  if (rule == doc.end() || !rule->is_string())
    fail("rule", "expected \"plane\", \"wall\" or \"table\"");
  const int k = findName(backgroundNames(), rule->get<std::string>());
  if (k <= 0) fail("rule", "expected \"plane\", \"wall\" or \"table\"");
  s.kind = BackgroundKind(k);
  // [lo, hi] within [min, max]; `needed`: the key must be given.
  auto range = [&](const char* key, double* r, double min, double max, bool needed) {
    auto it = doc.find(key);
    if (it == doc.end()) {
      if (needed) fail(key, "missing");
      return;
    }
    char what[96];
    std::snprintf(what, sizeof what, "expected [lo, hi] with %g <= lo <= hi <= %g", min, max);
    if (!it->is_array() || it->size() != 2 || !(*it)[0].is_number() || !(*it)[1].is_number())
      fail(key, what);
    r[0] = (*it)[0].get<double>(), r[1] = (*it)[1].get<double>();
    if (!(r[0] >= min && r[0] <= r[1] && r[1] <= max)) fail(key, what);
  };
  range("gap_mm", s.gap_mm, 0, 5000, true);
  if (s.kind == BackgroundKind::kWall)
    range("tilt_deg", s.tilt_deg, 0, 80, true);
  else if (doc.contains("tilt_deg"))
    fail("tilt_deg", "only for the wall rule");
  if (s.kind == BackgroundKind::kTable)
    range("elevation_deg", s.elevation_deg, 5, 90, true);
  else if (doc.contains("elevation_deg"))
    fail("elevation_deg", "only for the table rule");
  return s;
}

BackgroundSpec loadBackground(const std::string& spec) {
  const bool file = spec.find('/') != std::string::npos ||
                    (spec.size() > 5 && spec.compare(spec.size() - 5, 5, ".json") == 0);
  if (!file) {
    if (findName(backgroundNames(), spec) < 0)
      throw Error("unknown background '" + spec + "' (" + joinNames(backgroundNames()) +
                  ", or a background .json file)");
    return builtinBackground(parseBackground(spec));
  }
  return parseBackgroundJson(readFile(spec), spec);
}

BackgroundPlane placeBackground(BackgroundKind kind, uint64_t seed, size_t pose, size_t view,
                                const Camera& cam, const float* positions, size_t vertex_count) {
  return placeBackground(builtinBackground(kind), seed, pose, view, cam, positions, vertex_count);
}

BackgroundPlane placeBackground(const BackgroundSpec& spec, uint64_t seed, size_t pose, size_t view,
                                const Camera& cam, const float* positions, size_t vertex_count) {
  BackgroundPlane plane;
  const BackgroundKind kind = spec.kind;
  if (kind == BackgroundKind::kNone || vertex_count == 0) return plane;
  const uint64_t key = backgroundKey(seed, pose, view);
  auto u = [&](Stream s) { return uniform01(key, 0, s); };
  double n[3] = {0, 0, -1}; // toward the camera
  double gap = lerp(spec.gap_mm[0], spec.gap_mm[1], u(kGap));
  if (kind == BackgroundKind::kWall) {
    // (0, 0, -1) turned by `tilt` about the image-plane axis (cos axis, sin axis, 0).
    const double tilt = lerp(spec.tilt_deg[0], spec.tilt_deg[1], u(kTilt)) * kPi / 180,
                 axis = 2 * kPi * u(kAxis);
    n[0] = -std::sin(tilt) * std::sin(axis);
    n[1] = std::sin(tilt) * std::cos(axis);
    n[2] = -std::cos(tilt);
  } else if (kind == BackgroundKind::kTable) {
    // Up the image (-y) and toward the camera (-z): the camera `e` above the table.
    const double e = lerp(spec.elevation_deg[0], spec.elevation_deg[1], u(kElevation)) * kPi / 180;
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
