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
// Counter streams of a pixel's draws.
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

// The inverse of the standard normal CDF (P. J. Acklam's rational approximation, relative error
// below 1.2e-9 over (0, 1)): one normal draw per uniform draw, no trigonometry.
double inverseNormal(double p) {
  static const double a[6] = {-3.969683028665376e+01, 2.209460984245205e+02,
                              -2.759285104469687e+02, 1.383577518672690e+02,
                              -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[5] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                              6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[6] = {-7.784894002430293e-03, -3.223964580411365e-01,
                              -2.400758277161838e+00, -2.549732539343734e+00,
                              4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[4] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                              3.754408661907416e+00};
  const double low = 0.02425;
  if (p < low) {
    const double q = std::sqrt(-2 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  if (p > 1 - low) {
    const double q = std::sqrt(-2 * std::log(1 - p));
    return -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

// The window of the image that holds every pixel with a clean depth, widened by `margin` (what
// a stage reads or writes around them), clamped to the image: [x0, x1) x [y0, y1).
struct Box {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};
Box surfaceBox(const RasterMaps& maps, int margin) {
  Box b{maps.width, maps.height, 0, 0};
  for (int j = 0; j < maps.height; ++j) {
    const float* row = &maps.depth[size_t(j) * size_t(maps.width)];
    for (int i = 0; i < maps.width; ++i)
      if (std::isfinite(row[i])) {
        b.x0 = std::min(b.x0, i), b.x1 = std::max(b.x1, i + 1);
        b.y0 = std::min(b.y0, j), b.y1 = std::max(b.y1, j + 1);
      }
  }
  if (b.empty()) return Box{};
  b.x0 = std::max(0, b.x0 - margin), b.y0 = std::max(0, b.y0 - margin);
  b.x1 = std::min(maps.width, b.x1 + margin), b.y1 = std::min(maps.height, b.y1 + margin);
  return b;
}

// `v` sized for the image (n values) and `value` in the box: what the stages read there (they
// read and write nothing outside it).
template <typename T> void fillBox(std::vector<T>& v, size_t n, int w, const Box& b, T value) {
  if (v.size() != n) v.resize(n);
  for (int j = b.y0; j < b.y1; ++j)
    std::fill(v.begin() + std::ptrdiff_t(size_t(j) * size_t(w) + size_t(b.x0)),
              v.begin() + std::ptrdiff_t(size_t(j) * size_t(w) + size_t(b.x1)), value);
}

} // namespace

uint64_t sensorKey(uint64_t seed, size_t pose, size_t view) {
  return viewKey(seed, 0x73656e736f72ull, pose, view); // "sensor"
}

double sensorGaussian(uint64_t key, uint64_t pixel, uint64_t stream) {
  // uniform01 is in [0, 1); half a step up keeps it inside (0, 1).
  return inverseNormal(uniform01(key, pixel, stream) + 0x1.0p-54);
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
  const int window_r = m.window_px > 0 ? viewPixels(m.window_px / 2) : 0;
  const int fill_r = m.window_px > 0 ? viewPixels(3) : 0;
  const int fat_r = m.fattening_px > 0 ? viewPixels(m.fattening_px) : 0;
  const float inf = std::numeric_limits<float>::infinity();
  out.assign(n, 0.0f);
  // Every stage works inside the box around the surface pixels (a window's or fill's reach
  // around them): outside it nothing is measured.
  const Box box = surfaceBox(maps, std::max({window_r + fill_r, fat_r, 1}) + 1);
  if (box.empty()) return;
  fillBox(s.depth, n, w, box, inf);
  auto at = [w](int i, int j) { return size_t(j) * size_t(w) + size_t(i); };

  // 1. Lateral shift and 2. axial noise.
  const bool angles = m.lateral_angle_px > 0 || m.axial_angle_mm > 0;
  for (int j = box.y0; j < box.y1; ++j)
    for (int i = box.x0; i < box.x1; ++i) {
      const size_t p = at(i, j);
      if (!std::isfinite(maps.depth[p])) continue;
      double grazing = 0;
      if (angles) {
        const double theta = incidence(cam, maps, p, i, j);
        grazing = theta / (kPi / 2 - theta);
      }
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
    fillBox(s.disparity, n, w, box, 0.0f); // 0: no disparity
    for (int j = box.y0; j < box.y1; ++j)
      for (int i = box.x0; i < box.x1; ++i) {
        const size_t p = at(i, j);
        if (std::isfinite(s.depth[p])) s.disparity[p] = float(quantize(fb / s.depth[p]));
      }
    if (m.window_px > 0) {
      // Each dot whose window agrees fills the pixels within 3 sensor pixels of it, the nearest
      // dot's value winning (Handa et al. 2014's filter).
      const int r = window_r, fill = fill_r;
      const double density = std::min(1.0, m.dot_density * scale * scale);
      fillBox(s.filtered, n, w, box, 0.0f);
      fillBox(s.fill, n, w, box, 0.0f);
      // The pattern (fixed: a function of the pixel and the density only), made once per size.
      if (s.dots.size() != n || s.dot_density != density || s.dot_width != w) {
        s.dots.resize(n);
        for (int j = 0; j < h; ++j)
          for (int i = 0; i < w; ++i)
            s.dots[at(i, j)] = uniform01(kDotSeed, uint64_t(j) * 65536u + uint64_t(i), 0) < density;
        s.dot_density = density;
        s.dot_width = w;
      }
      // Inlier weights 1 / (1.44 r^2), r in sensor pixels (1 at the centre).
      const int side = 2 * r + 1;
      std::vector<double> weight(size_t(side) * size_t(side));
      for (int b = -r; b <= r; ++b)
        for (int a = -r; a <= r; ++a) {
          const double r2 = double(a * a + b * b) * scale * scale;
          weight[size_t(b + r) * size_t(side) + size_t(a + r)] = r2 == 0 ? 1.0 : 1.0 / (r2 * 1.44);
        }
      for (int j = std::max(r, box.y0); j < std::min(h - r, box.y1); ++j)
        for (int i = std::max(r, box.x0); i < std::min(w - r, box.x1); ++i) {
          const size_t c = at(i, j);
          if (!s.dots[c] || s.disparity[c] == 0) continue;
          // The window lies in the box: the box reaches r + fill past every surface pixel, or
          // the image's edge, which the loop keeps the window inside.
          int dots = 0, valid = 0, count = 0;
          double sum = 0;
          for (int b = -r; b <= r; ++b) {
            const float* d = &s.disparity[at(i - r, j + b)];
            const uint8_t* is_dot = &s.dots[at(i - r, j + b)];
            for (int a = 0; a < side; ++a) {
              dots += is_dot[a];
              if (d[a] > 0) valid += is_dot[a], sum += d[a], ++count;
            }
          }
          if (!(valid > m.window_valid * dots)) continue;
          const double mean = sum / count;
          int inliers = 0;
          for (int b = -r; b <= r; ++b) {
            const float* d = &s.disparity[at(i - r, j + b)];
            const uint8_t* is_dot = &s.dots[at(i - r, j + b)];
            const double* wt = &weight[size_t(b + r) * size_t(side)];
            for (int a = 0; a < side; ++a)
              inliers +=
                  d[a] > 0 && is_dot[a] && std::fabs(d[a] - mean) * wt[a] < m.window_inlier_px;
          }
          if (!(inliers > m.window_valid * dots)) continue;
          for (int b = -fill; b <= fill; ++b)
            for (int a = -fill; a <= fill; ++a) {
              const int r2 = a * a + b * b;
              if (r2 > fill * fill || i + a < 0 || i + a >= w || j + b < 0 || j + b >= h) continue;
              const size_t q = at(i + a, j + b);
              const float fw = 1.0f / float(1 + r2);
              if (s.fill[q] < fw) s.fill[q] = fw, s.filtered[q] = s.disparity[c];
            }
        }
      s.disparity.swap(s.filtered);
    }
    for (int j = box.y0; j < box.y1; ++j)
      for (int i = box.x0; i < box.x1; ++i) {
        const size_t p = at(i, j);
        if (s.disparity[p] <= 0) {
          s.depth[p] = inf;
          continue;
        }
        double d = s.disparity[p];
        if (m.disparity_noise_px > 0)
          d += m.disparity_noise_px * sensorGaussian(key, p, kDisparity);
        d = quantize(d);
        s.depth[p] = d > 0 ? float(fb / d) : inf;
      }
  }

  // 4. Edge fattening: across a step of the clean depth (the matching window straddling it),
  // a pixel takes the measurement of the nearest surface pixel within fattening_px.
  if (m.fattening_px > 0) {
    s.filtered = s.depth;
    const int r = fat_r;
    // The nearest clean depth over the (2r + 1)^2 window, separably: along each row, then down
    // each column of the rows' picks (the first of equal ones, rows before columns).
    fillBox(s.pick, n, w, box, uint32_t(0));
    for (int j = box.y0; j < box.y1; ++j)
      for (int i = box.x0; i < box.x1; ++i) {
        size_t best = at(std::max(0, i - r), j);
        for (int a = std::max(0, i - r) + 1; a <= std::min(w - 1, i + r); ++a)
          if (maps.depth[at(a, j)] < maps.depth[best]) best = at(a, j);
        s.pick[at(i, j)] = uint32_t(best);
      }
    for (int j = box.y0; j < box.y1; ++j)
      for (int i = box.x0; i < box.x1; ++i) {
        const size_t p = at(i, j);
        // Rows outside the box hold no surface: their picks are background (never nearer).
        const int b0 = std::max(box.y0, j - r), b1 = std::min(box.y1 - 1, j + r);
        size_t nearest = s.pick[at(i, b0)];
        for (int b = b0 + 1; b <= b1; ++b) {
          const size_t q = s.pick[at(i, b)];
          if (maps.depth[q] < maps.depth[nearest]) nearest = q;
        }
        if (maps.depth[nearest] < maps.depth[p] &&
            !(maps.depth[p] - maps.depth[nearest] <= m.fattening_mm))
          s.filtered[p] = s.depth[nearest];
      }
    s.depth.swap(s.filtered);
  }

  // 6. Flying pixels: the clean depth's 3 x 3 spread (the background is infinitely far).
  fillBox(s.valid, n, w, box, uint8_t(1));
  if (m.flying_mm > 0)
    for (int j = box.y0; j < box.y1; ++j)
      for (int i = box.x0; i < box.x1; ++i) {
        if (!std::isfinite(s.depth[at(i, j)])) continue;
        float lo = inf, hi = -inf;
        for (int b = std::max(0, j - 1); b <= std::min(h - 1, j + 1); ++b)
          for (int a = std::max(0, i - 1); a <= std::min(w - 1, i + 1); ++a) {
            const float d = maps.depth[at(a, b)];
            lo = std::min(lo, d), hi = std::max(hi, d);
          }
        if (!(hi - lo <= m.flying_mm)) s.valid[at(i, j)] = 0;
      }

  // 5. Shadows: what the second viewpoint, at x = b in camera space, does not see. Its camera
  // has the same intrinsics and an image widened by the largest disparity, on the side the scene
  // moves to; a pixel is lit when either projector pixel next to its point is not nearer.
  if (m.shadow_baseline_mm != 0) {
    const double b = m.shadow_baseline_mm;
    float z_min = inf;
    for (int j = box.y0; j < box.y1; ++j)
      for (int i = box.x0; i < box.x1; ++i) z_min = std::min(z_min, maps.depth[at(i, j)]);
    const double shift_max = cam.fx * std::fabs(b) / std::max(double(z_min), double(kNearMm));
    const int margin = int(std::ceil(std::min(shift_max, 4.0 * w))) + 2;
    Camera second = cam;
    second.width = w + margin;
    if (b > 0) second.cx = cam.cx + margin; // the scene moves left (u - f b / z)
    second.camera_from_hand[3] -= b;        // p_second = p_cam - (b, 0, 0)
    rasterize(s.second, s.raster, second, scene.positions, scene.normals, scene.vertex_count,
              scene.indices, scene.triangle_count, scene.part_ids);
    for (int j = box.y0; j < box.y1; ++j)
      for (int i = box.x0; i < box.x1; ++i) {
        const size_t p = at(i, j);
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

  // 7. Range, and what is left invalid.
  for (int j = box.y0; j < box.y1; ++j)
    for (int i = box.x0; i < box.x1; ++i) {
      const size_t p = at(i, j);
      const float z = s.depth[p];
      if (!s.valid[p] || !std::isfinite(z) || z < m.min_mm || (m.max_mm > 0 && z > m.max_mm))
        continue;
      out[p] = z;
    }
}

} // namespace hs
