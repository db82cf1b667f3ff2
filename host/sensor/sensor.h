// handsynth: what a depth camera makes of a rendered view. A sensor model is a set of stages
// applied per view after rasterization, each with its parameters (all zero: the stage is off):
//
//   1. lateral: each pixel reads the clean depth at its centre moved by a Gaussian shift of
//      sigma_L(theta) = lateral_px + lateral_angle_px theta / (pi/2 - theta) pixels per axis
//      (bilinear between four surface pixels; the nearest one next to the background);
//   2. axial: z += sigma_z N(0, 1), sigma_z = axial_mm + axial_quad_mm (z/1000 - axial_quad_m)^2
//      + axial_linear_mm_per_m max(z - axial_knee_mm, 0) / 1000
//      + axial_angle_mm / sqrt(z/1000) theta^2 / (pi/2 - theta)^2   (z, mm);
//   3. disparity (baseline_mm > 0; structured light, active stereo): d = f b / z with f the
//      view's fx, quantized to disparity_step_px; the correlation-window test (window_px > 0)
//      on it; then d + N(0, disparity_noise_px) quantized again, and z' = f b / d;
//   4. edge fattening (fattening_px > 0): a pixel within fattening_px of a surface more than
//      fattening_mm in front of it (in the clean depth) takes that surface's measurement (the
//      matching window's foreground; the nearest such pixel's);
//   5. shadows (shadow_baseline_mm != 0): pixels a second viewpoint at x = shadow_baseline_mm
//      in camera space (the projector, the second imager) cannot see are invalid: a second pass
//      of the same rasterizer from there;
//   6. flying pixels (flying_mm > 0): invalid where the clean depth's 3 x 3 max - min exceeds
//      flying_mm (mixed pixels at discontinuities);
//   7. range: invalid outside [min_mm, max_mm].
// theta is the angle between the surface normal (the normal map) and the ray to the pixel. Pixel
// parameters are in the sensor's own pixels (native_width_px): in a view of width W they are
// scaled by W / native_width_px (shifts, windows), and disparities use the sensor's focal length
// fx native_width_px / W.
// Invalid pixels are 0. The noise is counter-based: a pixel's draws depend only on (seed, pose
// index, view, pixel), never on threads, chunks, back ends, shards or resume.
//
// The built-in models are files data/sensors/<name>.json (ideal, kinect-v1, kinect-azure,
// realsense-d435, nguyen), read like any sensor file: a new model is one new file.
#pragma once

#include "host/render/camera.h"
#include "host/render/raster.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hs {

struct SensorModel {
  std::string name = "ideal";
  std::string description;
  double min_mm = 0, max_mm = 0; // range; max_mm 0: no upper limit
  // The sensor's image width: pixel parameters (shifts, disparities, windows) are in its pixels,
  // and a view of width W is its image resampled by W / native_width_px (0: the view's pixels).
  double native_width_px = 0;
  double lateral_px = 0, lateral_angle_px = 0;
  double axial_mm = 0, axial_quad_mm = 0, axial_quad_m = 0, axial_linear_mm_per_m = 0,
         axial_knee_mm = 0, axial_angle_mm = 0;
  double baseline_mm = 0, disparity_step_px = 0, disparity_noise_px = 0;
  int window_px = 0;           // odd; the correlation window of structured light
  double dot_density = 0;      // fraction of pixels with a projected dot
  double window_valid = 0;     // fraction of the window's dots that must match
  double window_inlier_px = 0; // how far (weighted) a dot's disparity may be from the mean
  int fattening_px = 0;
  double fattening_mm = 0;
  double shadow_baseline_mm = 0;
  double flying_mm = 0;

  // No stage on: the clean depth is the sensor's (no sensor outputs are written).
  bool ideal() const;
  // The parameters as one JSON object (dataset.json, the run record).
  std::string json() const;
};

// The built-in models' names (the files in data/sensors/), sorted.
std::vector<std::string> sensorNames();

// `spec`: a built-in name or a path to a sensor file (JSON); "ideal" needs no file. Every key is
// checked: unknown keys, missing ones, wrong types and values outside their ranges are hs::Error
// naming the file and the key.
SensorModel loadSensor(const std::string& spec);
SensorModel parseSensorJson(const std::string& text, const std::string& origin);

// Per-thread scratch of the sensor stage (nothing allocated per view once warm).
struct SensorScratch {
  RasterMaps second; // the second viewpoint's depth (shadows)
  RasterScratch raster;
  std::vector<float> depth, disparity, fill, filtered;
  std::vector<uint32_t> pick;
  std::vector<uint8_t> valid;
  // The correlation window's sums, thresholds and fill disc.
  std::vector<float> window_rows, window_centres, inlier_limit, fill_weights;
  std::vector<std::ptrdiff_t> fill_offsets;
  std::vector<float> dots; // the projected dot pattern at the last view's size (1 = a dot)
  double dot_density = -1;
  int dot_width = 0;
};

// The scene of a view as the rasterizer saw it (for the second viewpoint's pass).
struct SensorScene {
  const float* positions = nullptr; // hand space, 3 per vertex
  const float* normals = nullptr;
  size_t vertex_count = 0;
  const uint32_t* indices = nullptr;
  size_t triangle_count = 0;
  const uint8_t* part_ids = nullptr;
};

// The sensor depth of one view (`maps`, rasterized with `camera` from `scene`) into `out`
// (width x height, mm, 0 = invalid), its noise drawn from (seed, pose, view).
void applySensor(const SensorModel& model, uint64_t seed, size_t pose, size_t view,
                 const Camera& camera, const RasterMaps& maps, const SensorScene& scene,
                 SensorScratch& scratch, std::vector<float>& out);

// A standard normal draw from the counters (a ziggurat over counter draws of (key, pixel, stream));
// exposed for tests.
double sensorGaussian(uint64_t key, uint64_t pixel, uint64_t stream);
// The key of (seed, pose, view).
uint64_t sensorKey(uint64_t seed, size_t pose, size_t view);

} // namespace hs
