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

// Standard normal draws by the ziggurat of Marsaglia & Tsang (J. Stat. Softw. 5(8), 2000), 128
// layers, in double; the tables are theirs (r = 3.442619855899, v = 9.91256303526217e-3), built
// the same way. Layer iz spans x in [0, w[iz]] under the density's ordinates f[iz] (its
// bottom) .. f[iz - 1]; |x| < k[iz] w[iz] lies under the curve in every layer (98.8% of draws
// return there); layer 0 is the base strip with the tail beyond r.
struct Ziggurat {
  static constexpr double kR = 3.442619855899, kV = 9.91256303526217e-3;
  double k[128], w[128], f[128];
  Ziggurat() {
    double dn = kR, tn = kR;
    const double q = kV / std::exp(-0.5 * dn * dn);
    k[0] = dn / q;
    k[1] = 0;
    w[0] = q;
    w[127] = dn;
    f[0] = 1;
    f[127] = std::exp(-0.5 * dn * dn);
    for (int i = 126; i >= 1; --i) {
      dn = std::sqrt(-2 * std::log(kV / dn + std::exp(-0.5 * dn * dn)));
      k[i + 1] = dn / tn;
      tn = dn;
      f[i] = std::exp(-0.5 * dn * dn);
      w[i] = dn;
    }
  }
};
const Ziggurat kZiggurat;

// A uniform in (0, 1) from 64 random bits.
inline double openUniform(uint64_t bits) {
  return (double(bits >> 11) + 0.5) * 0x1.0p-53;
}

// One standard normal draw of `stream`. A draw takes a layer (bits 0-6) and a signed uniform
// (bits 11-63) from one counter; the rare rejections take further counters of the same pixel
// (attempt a: stream + a 2^32), so the value depends on (key, pixel, stream) only.
double gaussian(const CounterDraws& pixel, uint64_t stream) {
  const Ziggurat& z = kZiggurat;
  for (uint64_t attempt = 0;; ++attempt) {
    const uint64_t id = stream + (attempt << 32);
    const uint64_t bits = pixel.bits(id);
    const int iz = int(bits & 127);
    const double u = double(int64_t(bits) >> 11) * 0x1.0p-52; // [-1, 1)
    const double x = u * z.w[iz];
    if (std::fabs(u) < z.k[iz]) return x;
    if (iz == 0) { // the tail beyond r (Marsaglia 1964)
      for (uint64_t t = 1;; ++t) {
        const double tx = -std::log(openUniform(pixel.bits(id + (t << 48)))) / Ziggurat::kR;
        const double ty = -std::log(openUniform(pixel.bits(id + (t << 48) + (uint64_t(1) << 47))));
        if (ty + ty >= tx * tx) return u > 0 ? Ziggurat::kR + tx : -Ziggurat::kR - tx;
      }
    }
    const double uw = openUniform(pixel.bits(id + (uint64_t(1) << 47)));
    if (z.f[iz] + uw * (z.f[iz - 1] - z.f[iz]) < std::exp(-0.5 * x * x)) return x;
  }
}

// The correlation window's loops along a row of centres (separate functions, so that the
// compiler knows the rows do not overlap and vectorizes them): one column offset's pixels added
// to the sums, counts of pixels with a disparity, dots, and dots with a disparity ...
void addWindowColumn(const float* __restrict d, const float* __restrict is_dot, size_t n,
                     float* __restrict sum, float* __restrict count, float* __restrict dots,
                     float* __restrict valid) {
  for (size_t k = 0; k < n; ++k) {
    const float has = d[k] > 0 ? 1.0f : 0.0f;
    sum[k] += d[k]; // 0 where there is none
    count[k] += has;
    dots[k] += is_dot[k];
    valid[k] += has * is_dot[k];
  }
}

// ... rows added ...
void addTo(const float* __restrict row, size_t n, float* __restrict sum) {
  for (size_t k = 0; k < n; ++k) sum[k] += row[k];
}

// ... and one window offset's inliers counted: dots with a disparity within `limit` of the mean.
void addInliers(const float* __restrict d, const float* __restrict is_dot,
                const float* __restrict mean, size_t n, float limit, float* __restrict inliers) {
  for (size_t k = 0; k < n; ++k)
    inliers[k] += (d[k] > 0) & (is_dot[k] > 0) & (std::fabs(d[k] - mean[k]) < limit) ? 1.0f : 0.0f;
}

// A window of the image, [x0, x1) x [y0, y1).
struct Box {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

// The window that holds every pixel with a clean depth.
Box surfaceBox(const RasterMaps& maps) {
  Box b{maps.width, maps.height, 0, 0};
  const float inf = std::numeric_limits<float>::infinity();
  for (int j = 0; j < maps.height; ++j) {
    const float* row = &maps.depth[size_t(j) * size_t(maps.width)];
    // The depth is finite or +infinity (the rasterizer's background): a count the compiler
    // vectorizes finds the rows with surface, then the ends are searched from both sides.
    int any = 0;
    for (int i = 0; i < maps.width; ++i) any += row[i] < inf;
    if (any == 0) continue;
    int first = 0, last = maps.width - 1;
    while (!(row[first] < inf)) ++first;
    while (!(row[last] < inf)) --last;
    b.x0 = std::min(b.x0, first), b.x1 = std::max(b.x1, last + 1);
    b.y0 = std::min(b.y0, j), b.y1 = j + 1;
  }
  return b.empty() ? Box{} : b;
}

// `b` widened by `margin` (what a stage reads or writes around it), clamped to the image.
Box widen(const Box& b, int margin, int width, int height) {
  if (b.empty()) return b;
  return Box{std::max(0, b.x0 - margin), std::max(0, b.y0 - margin), std::min(width, b.x1 + margin),
             std::min(height, b.y1 + margin)};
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
  return gaussian(CounterDraws(key, pixel), stream);
}

void applySensor(const SensorModel& m, uint64_t seed, size_t pose, size_t view, const Camera& cam,
                 const RasterMaps& maps, const SensorScene& scene, SensorScratch& s,
                 std::vector<float>& out) {
  const int w = maps.width, h = maps.height;
  const size_t n = size_t(w) * size_t(h);
  const uint64_t key_mix = CounterDraws::seedMix(sensorKey(seed, pose, view));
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
  const Box surface = surfaceBox(maps);
  const Box box = widen(surface, std::max({window_r + fill_r, fat_r, 1}) + 1, w, h);
  if (box.empty()) return;
  fillBox(s.depth, n, w, box, inf);
  auto at = [w](int i, int j) { return size_t(j) * size_t(w) + size_t(i); };

  // 1. Lateral shift and 2. axial noise.
  const bool angles = m.lateral_angle_px > 0 || m.axial_angle_mm > 0;
  const double lateral_px = m.lateral_px / scale, lateral_angle_px = m.lateral_angle_px / scale;
  for (int j = box.y0; j < box.y1; ++j)
    for (int i = box.x0; i < box.x1; ++i) {
      const size_t p = at(i, j);
      if (!std::isfinite(maps.depth[p])) continue;
      double grazing = 0;
      if (angles) {
        const double theta = incidence(cam, maps, p, i, j);
        grazing = theta / (kPi / 2 - theta);
      }
      const CounterDraws draws = CounterDraws::fromMix(key_mix, p);
      double z = maps.depth[p];
      const double sigma_l = lateral_px + lateral_angle_px * grazing;
      if (sigma_l > 0) {
        z = sampleDepth(maps, i + sigma_l * gaussian(draws, kShiftX),
                        j + sigma_l * gaussian(draws, kShiftY));
        if (!std::isfinite(z)) continue;
      }
      // The terms a model leaves at 0 are skipped (branches on the model, always predicted).
      const double zm = z * 1e-3;
      double sigma_z = m.axial_mm;
      if (m.axial_quad_mm != 0)
        sigma_z += m.axial_quad_mm * (zm - m.axial_quad_m) * (zm - m.axial_quad_m);
      if (m.axial_linear_mm_per_m != 0)
        sigma_z += m.axial_linear_mm_per_m * std::max(zm - m.axial_knee_mm * 1e-3, 0.0);
      if (m.axial_angle_mm != 0) sigma_z += m.axial_angle_mm / std::sqrt(zm) * grazing * grazing;
      if (sigma_z > 0) z += sigma_z * gaussian(draws, kAxial);
      s.depth[p] = z > 0 ? float(z) : inf;
    }

  // 3. Disparity: quantized, the correlation window, then noise and quantized again.
  if (m.baseline_mm > 0) {
    const double fb = cam.fx * scale * m.baseline_mm, step = m.disparity_step_px;
    const double per_step = step > 0 ? 1 / step : 0;
    auto quantize = [&](double d) { return step > 0 ? std::nearbyint(d * per_step) * step : d; };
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
            s.dots[at(i, j)] =
                uniform01(kDotSeed, uint64_t(j) * 65536u + uint64_t(i), 0) < density ? 1.0f : 0.0f;
        s.dot_density = density;
        s.dot_width = w;
      }
      // Inlier thresholds: a dot is an inlier when |d - mean| / (1.44 r^2) < window_inlier_px,
      // r its distance from the centre in sensor pixels (1 at the centre).
      const int side = 2 * r + 1;
      s.inlier_limit.resize(size_t(side) * size_t(side));
      for (int b = -r; b <= r; ++b)
        for (int a = -r; a <= r; ++a) {
          const double r2 = double(a * a + b * b) * scale * scale;
          s.inlier_limit[size_t(b + r) * size_t(side) + size_t(a + r)] =
              float(m.window_inlier_px * (r2 == 0 ? 1.0 : r2 * 1.44));
        }
      // The fill's disc (the pixels within `fill` of a dot, nearer ones weighing more).
      s.fill_offsets.clear();
      s.fill_weights.clear();
      for (int b = -fill; b <= fill; ++b)
        for (int a = -fill; a <= fill; ++a)
          if (a * a + b * b <= fill * fill) {
            s.fill_offsets.push_back(std::ptrdiff_t(b) * w + a);
            s.fill_weights.push_back(1.0f / float(1 + a * a + b * b));
          }
      // The centres are surface pixels (only they have a disparity) whose window lies in the
      // image; fill <= r keeps their discs inside it too. The box reaches r + fill past every
      // surface pixel (or the image's edge), so every window reads what this view wrote.
      // The window sums are taken separably (along the rows into s.window_rows, then down the
      // columns), the inlier counts a row of centres at a time, one pass along the row per window
      // offset: loops that vectorize. Disparities are multiples of disparity_step_px, so their
      // sums are exact in any order.
      const int c0 = std::max(r, surface.x0), i1 = std::min(w - r, surface.x1);
      const int j0 = std::max(r, surface.y0), j1 = std::min(h - r, surface.y1);
      if (c0 < i1 && j0 < j1) {
        // The sums are taken over a whole number of 16-column vectors where the image allows
        // (the extra centres, left or right of the surface, are not used): columns i0 ..
        // i0 + cols - 1, centres c0 .. i1 - 1 among them.
        const int want = (i1 - c0 + 15) / 16 * 16;
        const int i0 = std::max(r, std::min(c0, w - r - want));
        const size_t cols = size_t(std::min(want, w - r - i0)), rows = size_t(j1 - j0 + 2 * r);
        // Per row of the windows (image rows j0 - r .. j1 + r - 1) and centre column: the sum of
        // the disparities, the number of pixels with one, of dots, of dots with one.
        s.window_rows.assign(rows * cols * 4, 0.0f);
        for (size_t y = 0; y < rows; ++y) {
          float* sum = &s.window_rows[y * cols * 4];
          float* count = sum + cols;
          float* dots = count + cols;
          float* valid = dots + cols;
          for (int a = -r; a <= r; ++a) {
            const size_t p = at(i0 + a, j0 - r + int(y));
            addWindowColumn(&s.disparity[p], &s.dots[p], cols, sum, count, dots, valid);
          }
        }
        s.window_centres.resize(cols * 5);
        float* sum = s.window_centres.data();
        float* count = sum + cols;
        float* dots = count + cols;
        float* valid = dots + cols;
        float* inliers = valid + cols;
        for (int j = j0; j < j1; ++j) {
          std::fill(sum, sum + cols * 5, 0.0f);
          for (int b = 0; b < side; ++b)
            addTo(&s.window_rows[size_t(j - j0 + b) * cols * 4], cols * 4, sum);
          for (size_t k = 0; k < cols; ++k) sum[k] = count[k] > 0 ? sum[k] / count[k] : 0.0f;
          const float* mean = sum;
          for (int b = -r; b <= r; ++b)
            for (int a = -r; a <= r; ++a) {
              const size_t p = at(i0 + a, j + b);
              addInliers(&s.disparity[p], &s.dots[p], mean, cols,
                         s.inlier_limit[size_t(b + r) * size_t(side) + size_t(a + r)], inliers);
            }
          for (int i = c0; i < i1; ++i) {
            const size_t c = at(i, j), k = size_t(i - i0);
            if (!s.dots[c] || s.disparity[c] == 0) continue;
            const double need = m.window_valid * dots[k];
            if (!(valid[k] > need) || !(inliers[k] > need)) continue;
            for (size_t q = 0; q < s.fill_offsets.size(); ++q) {
              const size_t t = size_t(std::ptrdiff_t(c) + s.fill_offsets[q]);
              if (s.fill[t] < s.fill_weights[q])
                s.fill[t] = s.fill_weights[q], s.filtered[t] = s.disparity[c];
            }
          }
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
          d += m.disparity_noise_px * gaussian(CounterDraws::fromMix(key_mix, p), kDisparity);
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
  // has the same intrinsics; its image covers the rows of the surface and its columns widened by
  // the largest disparity, on the side the scene moves to (u - f b / z): a point's projector
  // pixel, and so whatever hides the point from the projector, lies in it. A pixel is lit when
  // either projector pixel next to its point is not nearer.
  if (m.shadow_baseline_mm != 0) {
    const double b = m.shadow_baseline_mm, fb = cam.fx * b;
    float z_min = inf;
    for (int j = surface.y0; j < surface.y1; ++j)
      for (int i = surface.x0; i < surface.x1; ++i) z_min = std::min(z_min, maps.depth[at(i, j)]);
    const double shift_max = cam.fx * std::fabs(b) / std::max(double(z_min), double(kNearMm));
    const int margin = int(std::ceil(std::min(shift_max, 4.0 * w))) + 2;
    // The second image's column 0 and row 0 are the view's column x0 and row surface.y0.
    const int x0 = surface.x0 - (b > 0 ? margin : 0);
    Camera second = cam;
    second.width = surface.x1 - surface.x0 + margin;
    second.height = surface.y1 - surface.y0;
    second.cx = cam.cx - x0;
    second.cy = cam.cy - surface.y0;
    second.camera_from_hand[3] -= b; // p_second = p_cam - (b, 0, 0)
    rasterize(s.second, s.raster, second, scene.positions, scene.normals, scene.vertex_count,
              scene.indices, scene.triangle_count, scene.part_ids);
    for (int j = surface.y0; j < surface.y1; ++j) {
      const float* second_row = &s.second.depth[size_t(j - surface.y0) * size_t(second.width)];
      for (int i = surface.x0; i < surface.x1; ++i) {
        const size_t p = at(i, j);
        const double z = maps.depth[p];
        if (!std::isfinite(z)) continue;
        const double up = i + 0.5 - fb / z - x0;
        const int k0 = int(std::floor(up - 0.5));
        const double tol = std::max(1.0, 0.01 * z);
        bool lit = false;
        for (int k = k0; k <= k0 + 1; ++k) {
          if (k < 0 || k >= second.width) continue;
          lit = lit || !(second_row[k] < z - tol);
        }
        if (!lit) s.valid[p] = 0;
      }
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
