// The sensor stages (host/sensor/sensor.h), in order, on one view.
#include "host/render/raster.h"
#include "host/sensor/sensor.h"
#include "host/util/random.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hs {

namespace {

constexpr double kPi = 3.14159265358979323846;
// Counter streams of a pixel's draws (sensorGaussian uses 2 s and 2 s + 1).
enum Stream : uint64_t { kShiftX = 0, kShiftY = 1, kAxial = 2, kDisparity = 3 };
// The projected dot pattern: fixed, like a projector's (the same for every view).
constexpr uint64_t kDotSeed = 0x6b696e656374ull;

// Angle between the surface normal and the ray to pixel (i, j), radians in [0, pi/2).
double incidence(const Camera& cam, const RasterMaps& maps, size_t p, int i, int j) {
  const float* n = &maps.normal[p * 3];
  const double rx = (i + 0.5 - cam.cx) / cam.fx, ry = (j + 0.5 - cam.cy) / cam.fy;
  const double rl = std::sqrt(rx * rx + ry * ry + 1.0);
  const double c = std::fabs(double(n[0]) * rx + double(n[1]) * ry + double(n[2])) / rl;
  return std::acos(std::min(1.0, c)) * (1 - 1e-9); // theta < pi/2 strictly
}

// The clean depth at (x, y) in pixel-centre coordinates (pixel i's centre at i): bilinear
// between the four pixels around when all four are surface, else the nearest pixel's.
float sampleDepth(const RasterMaps& maps, double x, double y) {
  const int w = maps.width, h = maps.height;
  const double fx = std::floor(x), fy = std::floor(y);
  const int x0 = int(fx), y0 = int(fy);
  const double ax = x - fx, ay = y - fy;
  auto at = [&](int i, int j) {
    if (i < 0 || j < 0 || i >= w || j >= h) return std::numeric_limits<float>::infinity();
    return maps.depth[size_t(j) * size_t(w) + size_t(i)];
  };
  const float d00 = at(x0, y0), d10 = at(x0 + 1, y0), d01 = at(x0, y0 + 1),
              d11 = at(x0 + 1, y0 + 1);
  if (std::isfinite(d00) && std::isfinite(d10) && std::isfinite(d01) && std::isfinite(d11))
    return float((1 - ay) * ((1 - ax) * d00 + ax * d10) + ay * ((1 - ax) * d01 + ax * d11));
  return at(int(std::lround(x)), int(std::lround(y)));
}

} // namespace

uint64_t sensorKey(uint64_t seed, size_t pose, size_t view) {
  return splitmix64(splitmix64(splitmix64(seed ^ 0x73656e736f72ull) ^ uint64_t(pose)) ^
                    uint64_t(view));
}

double sensorGaussian(uint64_t key, uint64_t pixel, uint64_t stream) {
  const double u1 = uniform01(key, pixel, 2 * stream), u2 = uniform01(key, pixel, 2 * stream + 1);
  return std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * kPi * u2);
}

void applySensor(const SensorModel& m, uint64_t seed, size_t pose, size_t view, const Camera& cam,
                 const RasterMaps& maps, const SensorScene& scene, SensorScratch& s,
                 std::vector<float>& out) {
  const int w = maps.width, h = maps.height;
  const size_t n = size_t(w) * size_t(h);
  const uint64_t key = sensorKey(seed, pose, view);
  // Pixel parameters are the sensor's own pixels: a view `scale` times narrower than the
  // sensor's image is that image resampled (disparities in the sensor's pixels, shifts and
  // windows in the view's).
  const double scale = m.native_width_px > 0 ? m.native_width_px / double(w) : 1.0;
  auto viewPixels = [&](double native_px) {
    return std::max(1, int(std::lround(native_px / scale)));
  };
  const float inf = std::numeric_limits<float>::infinity();
  out.assign(n, 0.0f);
  s.depth.assign(n, inf);

  // 1. Lateral shift and 2. axial noise.
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const size_t p = size_t(j) * size_t(w) + size_t(i);
      if (!std::isfinite(maps.depth[p])) continue;
      const double theta = incidence(cam, maps, p, i, j);
      const double grazing = theta / (kPi / 2 - theta);
      double z = maps.depth[p];
      const double sigma_l = (m.lateral_px + m.lateral_angle_px * grazing) / scale;
      if (sigma_l > 0) {
        z = sampleDepth(maps, i + sigma_l * sensorGaussian(key, p, kShiftX),
                        j + sigma_l * sensorGaussian(key, p, kShiftY));
        if (!std::isfinite(z)) continue;
      }
      const double zm = z / 1000.0;
      const double sigma_z = m.axial_mm +
                             m.axial_quad_mm * (zm - m.axial_quad_m) * (zm - m.axial_quad_m) +
                             m.axial_linear_mm_per_m * std::max(z - m.axial_knee_mm, 0.0) / 1000.0 +
                             m.axial_angle_mm / std::sqrt(zm) * grazing * grazing;
      if (sigma_z > 0) z += sigma_z * sensorGaussian(key, p, kAxial);
      s.depth[p] = z > 0 ? float(z) : inf;
    }

  // 3. Disparity: quantized, the correlation window, then noise and quantized again.
  if (m.baseline_mm > 0) {
    const double fb = cam.fx * scale * m.baseline_mm, step = m.disparity_step_px;
    auto quantize = [&](double d) { return step > 0 ? std::nearbyint(d / step) * step : d; };
    s.disparity.assign(n, 0.0f); // 0: no disparity
    for (size_t p = 0; p < n; ++p)
      if (std::isfinite(s.depth[p])) s.disparity[p] = float(quantize(fb / s.depth[p]));
    if (m.window_px > 0) {
      // Each dot whose window agrees fills the pixels within 3 px of it, the nearest dot's value
      // winning (Handa et al. 2014's filter).
      const int r = viewPixels(m.window_px / 2), fill = viewPixels(3);
      const double density = std::min(1.0, m.dot_density * scale * scale);
      std::vector<float> filtered(n, 0.0f);
      s.fill.assign(n, 0.0f);
      auto dot = [&](int i, int j) {
        return uniform01(kDotSeed, uint64_t(j) * 65536u + uint64_t(i), 0) < density;
      };
      for (int j = r; j + r < h; ++j)
        for (int i = r; i + r < w; ++i) {
          const size_t c = size_t(j) * size_t(w) + size_t(i);
          if (!dot(i, j) || s.disparity[c] == 0) continue;
          int dots = 0, valid = 0, count = 0;
          double sum = 0;
          for (int b = -r; b <= r; ++b)
            for (int a = -r; a <= r; ++a) {
              const float d = s.disparity[size_t(j + b) * size_t(w) + size_t(i + a)];
              const bool is_dot = dot(i + a, j + b);
              dots += is_dot;
              if (d > 0) valid += is_dot, sum += d, ++count;
            }
          if (!(valid > m.window_valid * dots)) continue;
          const double mean = sum / count;
          int inliers = 0;
          for (int b = -r; b <= r; ++b)
            for (int a = -r; a <= r; ++a) {
              const float d = s.disparity[size_t(j + b) * size_t(w) + size_t(i + a)];
              if (d <= 0 || !dot(i + a, j + b)) continue;
              const double r2 = double(a * a + b * b) * scale * scale; // sensor pixels
              const double weight = r2 == 0 ? 1.0 : 1.0 / (r2 * 1.44);
              inliers += std::fabs(d - mean) * weight < m.window_inlier_px;
            }
          if (!(inliers > m.window_valid * dots)) continue;
          for (int b = -fill; b <= fill; ++b)
            for (int a = -fill; a <= fill; ++a) {
              const int r2 = a * a + b * b;
              if (r2 > fill * fill) continue;
              const size_t q = size_t(j + b) * size_t(w) + size_t(i + a);
              const float weight = 1.0f / float(1 + r2);
              if (s.fill[q] < weight) s.fill[q] = weight, filtered[q] = s.disparity[c];
            }
        }
      s.disparity.swap(filtered);
    }
    for (size_t p = 0; p < n; ++p) {
      if (s.disparity[p] <= 0) {
        s.depth[p] = inf;
        continue;
      }
      double d = s.disparity[p];
      if (m.disparity_noise_px > 0) d += m.disparity_noise_px * sensorGaussian(key, p, kDisparity);
      d = quantize(d);
      s.depth[p] = d > 0 ? float(fb / d) : inf;
    }
  }

  // 4. Edge fattening: across a step of the clean depth (the matching window straddling it),
  // a pixel takes the measurement of the nearest surface pixel within fattening_px.
  if (m.fattening_px > 0) {
    std::vector<float> fat(s.depth);
    const int r = viewPixels(m.fattening_px);
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        const size_t p = size_t(j) * size_t(w) + size_t(i);
        size_t nearest = p;
        for (int b = std::max(0, j - r); b <= std::min(h - 1, j + r); ++b)
          for (int a = std::max(0, i - r); a <= std::min(w - 1, i + r); ++a) {
            const size_t q = size_t(b) * size_t(w) + size_t(a);
            if (maps.depth[q] < maps.depth[nearest]) nearest = q;
          }
        if (nearest != p && !(maps.depth[p] - maps.depth[nearest] <= m.fattening_mm))
          fat[p] = s.depth[nearest];
      }
    s.depth.swap(fat);
  }

  // 6. Flying pixels: the clean depth's 3 x 3 spread (the background is infinitely far).
  s.valid.assign(n, 1);
  if (m.flying_mm > 0)
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        float lo = inf, hi = -inf;
        for (int b = std::max(0, j - 1); b <= std::min(h - 1, j + 1); ++b)
          for (int a = std::max(0, i - 1); a <= std::min(w - 1, i + 1); ++a) {
            const float d = maps.depth[size_t(b) * size_t(w) + size_t(a)];
            lo = std::min(lo, d), hi = std::max(hi, d);
          }
        if (!(hi - lo <= m.flying_mm)) s.valid[size_t(j) * size_t(w) + size_t(i)] = 0;
      }

  // 5. Shadows: what the second viewpoint, at x = b in camera space, does not see. Its camera
  // has the same intrinsics and an image widened by the largest disparity, on the side the scene
  // moves to; a pixel is lit when either projector pixel next to its point is not nearer.
  if (m.shadow_baseline_mm != 0) {
    const double b = m.shadow_baseline_mm;
    float z_min = inf;
    for (size_t p = 0; p < n; ++p) z_min = std::min(z_min, s.depth[p]);
    if (std::isfinite(z_min)) {
      const double shift_max = cam.fx * std::fabs(b) / std::max(double(z_min), double(kNearMm));
      const int margin = int(std::ceil(std::min(shift_max, 4.0 * w))) + 2;
      Camera second = cam;
      second.width = w + margin;
      if (b > 0) second.cx = cam.cx + margin; // the scene moves left (u - f b / z)
      second.camera_from_hand[3] -= b;        // p_second = p_cam - (b, 0, 0)
      rasterize(s.second, s.raster, second, scene.positions, scene.normals, scene.vertex_count,
                scene.indices, scene.triangle_count, scene.part_ids);
      for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
          const size_t p = size_t(j) * size_t(w) + size_t(i);
          const double z = maps.depth[p];
          if (!std::isfinite(z)) continue;
          const double up = i + 0.5 - cam.fx * b / z + (second.cx - cam.cx);
          const int k0 = int(std::floor(up - 0.5));
          const double tol = std::max(1.0, 0.01 * z);
          bool lit = false;
          for (int k = k0; k <= k0 + 1; ++k) {
            if (k < 0 || k >= second.width) continue;
            const float zs = s.second.depth[size_t(j) * size_t(second.width) + size_t(k)];
            lit = lit || !(zs < z - tol);
          }
          if (!lit) s.valid[p] = 0;
        }
    }
  }

  // 7. Range, and what is left invalid.
  for (size_t p = 0; p < n; ++p) {
    const float z = s.depth[p];
    if (!s.valid[p] || !std::isfinite(z) || z < m.min_mm || (m.max_mm > 0 && z > m.max_mm))
      continue;
    out[p] = z;
  }
}

} // namespace hs
