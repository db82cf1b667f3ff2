// handsynth: a background surface behind or under the hand, per view: the plane a depth camera
// sees around the hand (a wall behind it, a table under it). Drawn into a view's maps after the
// hand, exactly (ray-plane intersection per pixel, no tessellation), with its own part id, so
// that a sensor model (host/sensor/sensor.h) measures it and its edges with the hand; the
// hand's annotations (boxes, visibility, framing) stay about the hand.
//
// Kinds (`--background`): none; plane: facing the camera, 150 mm behind the hand; wall: facing
// the camera, tilted by t in [0, 30] deg about an image-plane axis at a uniform angle, g in
// [50, 400] mm behind the hand; table: under the hand as the image shows it (its normal toward
// the camera and up the image, the camera e in [25, 65] deg above it), g in [0, 60] mm below
// the hand. A background file (JSON, read strictly: every key checked, errors name the file and
// key) gives one of the three rules its own ranges of g, t and e (docs/sensors.md). "Behind" and
// "below" are along the plane's normal from the hand's last vertex, so the hand (forearm included)
// and the camera are always in front of the plane. Sampled from counters of (seed, pose index,
// view): the same plane whatever the threads, chunks or shards.
#pragma once

#include "host/render/camera.h"
#include "host/render/raster.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hs {

enum class BackgroundKind { kNone, kPlane, kWall, kTable };
// "none", "plane", "wall", "table" (backgroundNames(), in enum order); hs::Error naming the value
// and listing them otherwise.
const std::vector<std::string>& backgroundNames();
BackgroundKind parseBackground(const std::string& name);

// A background: its rule and the ranges its placement draws from (uniform in [lo, hi]).
struct BackgroundSpec {
  std::string name = "none"; // a built-in kind's name, or the file's "name"
  BackgroundKind kind = BackgroundKind::kNone;
  double gap_mm[2] = {0, 0};        // behind (plane, wall) or below (table) the hand
  double tilt_deg[2] = {0, 0};      // wall: about an image-plane axis at a uniform angle
  double elevation_deg[2] = {0, 0}; // table: the camera above it
  std::string origin;               // the file read ("" for a built-in kind)
  // The spec as JSON, for the run record and dataset.json (name, rule, ranges).
  std::string json() const;
};

// The built-in kinds' specs (the ranges above).
BackgroundSpec builtinBackground(BackgroundKind kind);
// A built-in kind's name, or a background .json file (a name with '/' or ending in .json):
// hs::Error naming the value (and the kinds) or the file and key.
BackgroundSpec loadBackground(const std::string& name_or_file);
BackgroundSpec parseBackgroundJson(const std::string& text, const std::string& origin);

// The plane n . p = offset_mm in camera space (p in mm; n unit, toward the camera: offset < 0).
struct BackgroundPlane {
  BackgroundKind kind = BackgroundKind::kNone;
  double normal[3] = {0, 0, -1};
  double offset_mm = 0;
};

// Beyond this depth the plane is not drawn (a grazing plane's far part).
constexpr double kBackgroundFarMm = 20000;

// The part id of background-surface pixels: one past the hand's (partNames().size()).
uint32_t backgroundPartId();

// The plane of `kind` for view `view` of pose `pose`, placed against the hand's vertices
// (hand space, 3 per vertex) as `camera` sees them; kind kNone when `kind` is, or when the
// camera would not be in front of it.
BackgroundPlane placeBackground(const BackgroundSpec& spec, uint64_t seed, size_t pose, size_t view,
                                const Camera& camera, const float* positions, size_t vertex_count);
// The built-in kind's placement (builtinBackground(kind)).
BackgroundPlane placeBackground(BackgroundKind kind, uint64_t seed, size_t pose, size_t view,
                                const Camera& camera, const float* positions, size_t vertex_count);

// Draws `plane` into `maps` where it is nearer than what is there (the background's +inf):
// depth, the normal (camera space) and backgroundPartId().
void drawBackground(const BackgroundPlane& plane, const Camera& camera, RasterMaps& maps);

} // namespace hs
