// The depth sensor models (host/sensor/sensor.h) against closed forms, on planes and steps
// rendered by the real rasterizer: the measured axial and lateral spread of each model against
// its formula (over at least 10^5 pixels), kinect-v1's depths on its quantized disparity levels,
// the projector's shadow band against b f (1/z_near - 1/z_far), flying pixels only at steps above
// the threshold, edge fattening, counter-based noise, and the sensor files' strict reading.
#include "host/render/raster.h"
#include "host/sensor/sensor.h"
#include "host/util/error.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Scene {
  std::vector<float> pos, nrm;
  std::vector<uint8_t> part;
  std::vector<uint32_t> idx;
  // A planar quad (a 2 x 2 grid of quads) with corners a, b, c, d (counter-clockwise seen from
  // the camera at the origin, which looks along +z), its normal toward the camera.
  void quad(const double a[3], const double b[3], const double c[3], const double d[3]) {
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double e2[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                   e1[0] * e2[1] - e1[1] * e2[0]};
    const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    const uint32_t base = uint32_t(part.size());
    for (int j = 0; j <= 2; ++j)
      for (int i = 0; i <= 2; ++i) {
        const double s = i / 2.0, t = j / 2.0;
        for (int k = 0; k < 3; ++k) {
          const double p = (1 - t) * ((1 - s) * a[k] + s * b[k]) + t * ((1 - s) * d[k] + s * c[k]);
          pos.push_back(float(p));
          nrm.push_back(float(n[k] / l));
        }
        part.push_back(1);
      }
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        const uint32_t v = base + uint32_t(j * 3 + i);
        idx.insert(idx.end(), {v, v + 1, v + 4, v, v + 4, v + 3});
      }
  }
  hs::SensorScene view() const {
    return {pos.data(), nrm.data(), part.size(), idx.data(), idx.size() / 3, part.data()};
  }
};

hs::Camera camera(double f, int w, int h) {
  hs::Camera cam;
  cam.name = "test";
  cam.fx = cam.fy = f;
  cam.cx = 0.5 * w;
  cam.cy = 0.5 * h;
  cam.width = w;
  cam.height = h;
  cam.camera_from_hand = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  return cam;
}

// The plane through (0, 0, z0) with unit normal n = (sin t, 0, -cos t) (tilted by t about the
// camera's y axis; facing the camera), large enough to fill the view.
Scene tiltedPlane(double z0, double tilt_rad, double half = 4000) {
  Scene s;
  const double c = std::cos(tilt_rad), sn = std::sin(tilt_rad);
  // In-plane axes: (cos t, 0, sin t) and (0, 1, 0).
  auto at = [&](double x, double y, double* p) { p[0] = x * c, p[1] = y, p[2] = z0 + x * sn; };
  double a[3], b[3], cc[3], d[3];
  const double hx = std::min(half, 0.9 * z0 / std::max(sn, 1e-9));
  at(-hx, -half, a), at(hx, -half, b), at(hx, half, cc), at(-hx, half, d);
  s.quad(a, d, cc, b); // wound to face -z (toward the camera)
  return s;
}

struct Rendered {
  hs::Camera cam;
  hs::RasterMaps maps;
  std::vector<float> sensor;
};

Rendered render(const Scene& scene, const hs::SensorModel& m, int w, int h, double f,
                uint64_t seed = 7, size_t pose = 3, size_t view = 1) {
  Rendered r;
  r.cam = camera(f, w, h);
  hs::RasterScratch rs;
  const hs::SensorScene sv = scene.view();
  hs::rasterize(r.maps, rs, r.cam, sv.positions, sv.normals, sv.vertex_count, sv.indices,
                sv.triangle_count, sv.part_ids, false);
  hs::SensorScratch ss;
  hs::applySensor(m, seed, pose, view, r.cam, r.maps, sv, ss, r.sensor);
  return r;
}

// The spread of a model on a plane: measured RMS of (sensor - clean depth) over valid pixels
// at least `border` from the image edge, and the predicted RMS from the closed form per pixel:
// sigma_z(z, theta)^2 + sigma_L(theta)^2 |grad z|^2 (mm^2), grad z in mm per pixel.
struct Spread {
  size_t pixels = 0;
  double measured = 0, predicted = 0;
};

// Lateral sigmas are in the sensor's pixels: `scale` of them per view pixel (native width / W).
Spread spreadOnPlane(const Rendered& r, double z0, double tilt, double sigma_axial_extra,
                     double (*axial)(double z, double theta), double (*lateral)(double theta),
                     double scale, int border = 6) {
  const double nx = std::sin(tilt), nz = -std::cos(tilt); // plane: nx x + nz z = nz z0
  const double c = nz * z0;
  double se = 0, sp = 0;
  Spread out;
  for (int j = border; j < r.maps.height - border; ++j)
    for (int i = border; i < r.maps.width - border; ++i) {
      const size_t p = size_t(j) * size_t(r.maps.width) + size_t(i);
      if (!(r.sensor[p] > 0)) continue;
      const double rx = (i + 0.5 - r.cam.cx) / r.cam.fx, ry = (j + 0.5 - r.cam.cy) / r.cam.fy;
      const double nr = nx * rx + nz; // n . (rx, ry, 1)
      const double z = c / nr;
      const double theta = std::acos(std::fabs(nr) / std::sqrt(rx * rx + ry * ry + 1));
      const double gu = -z * z * nx / (r.cam.fx * c); // dz/du
      const double e = r.sensor[p] - z;
      const double sl = lateral(theta) / scale, sa = axial(z, theta);
      se += e * e;
      sp += sa * sa + sl * sl * gu * gu + sigma_axial_extra * sigma_axial_extra;
      ++out.pixels;
    }
  out.measured = std::sqrt(se / double(out.pixels));
  out.predicted = std::sqrt(sp / double(out.pixels));
  return out;
}

double grazing(double theta) {
  return theta / (kPi / 2 - theta);
}
double nguyenAxial(double z, double theta) {
  const double zm = z / 1000;
  return 1.2 + 1.9 * (zm - 0.4) * (zm - 0.4) +
         0.1 / std::sqrt(zm) * grazing(theta) * grazing(theta);
}
double nguyenLateral(double theta) {
  return 0.8 + 0.035 * grazing(theta);
}
double azureAxial(double z, double) {
  return 0.5 + std::max(z - 500, 0.0) / 1000;
}
double azureLateral(double) {
  return 0.25;
}
double none(double, double) {
  return 0;
}
double noLateral(double) {
  return 0;
}

void expectWithin5Percent(const Spread& s, const std::string& what) {
  std::printf("  %s: %zu pixels, RMS %.4f mm measured, %.4f predicted (%.2f%%)\n", what.c_str(),
              s.pixels, s.measured, s.predicted, 100 * (s.measured / s.predicted - 1));
  EXPECT_GE(s.pixels, 100000u) << what;
  EXPECT_NEAR(s.measured / s.predicted, 1.0, 0.05) << what;
}

constexpr int kW = 480, kH = 360; // 172,800 pixels
constexpr double kF = 400;

// The model's pixels per view pixel at the test's width.
double scaleOf(const hs::SensorModel& m) {
  return m.native_width_px > 0 ? m.native_width_px / kW : 1.0;
}

TEST(Sensor, NguyenAxialAndLateralSpreadFollowTheirFormulas) {
  const hs::SensorModel m = hs::loadSensor("nguyen");
  // Facing the camera: the axial term alone (the lateral shift moves along a flat depth).
  for (double z : {500.0, 900.0, 1500.0}) {
    const Rendered r = render(tiltedPlane(z, 0), m, kW, kH, kF);
    expectWithin5Percent(spreadOnPlane(r, z, 0, 0, nguyenAxial, nguyenLateral, scaleOf(m)),
                         "nguyen z " + std::to_string(int(z)) + " facing");
  }
  // Tilted 40 and 60 deg: the lateral shift across the depth gradient dominates.
  for (double tilt : {40.0, 60.0}) {
    const double t = tilt * kPi / 180, z = tilt < 50 ? 700 : 1000; // the plane fills the view
    const Rendered r = render(tiltedPlane(z, t), m, kW, kH, kF);
    const Spread s = spreadOnPlane(r, z, t, 0, nguyenAxial, nguyenLateral, scaleOf(m));
    expectWithin5Percent(s, "nguyen z " + std::to_string(int(z)) + " tilt " +
                                std::to_string(int(tilt)));
    // The lateral part is what the tilt adds: without it the prediction is more than 10% low.
    const Spread axial_only = spreadOnPlane(r, z, t, 0, nguyenAxial, noLateral, scaleOf(m));
    EXPECT_GT(s.measured, 1.1 * axial_only.predicted);
  }
}

TEST(Sensor, KinectAzureAxialAndLateralSpreadFollowTheirFormulas) {
  const hs::SensorModel m = hs::loadSensor("kinect-azure");
  for (double z : {400.0, 1000.0, 2500.0}) {
    const Rendered r = render(tiltedPlane(z, 0), m, kW, kH, kF);
    expectWithin5Percent(spreadOnPlane(r, z, 0, 0, azureAxial, azureLateral, scaleOf(m)),
                         "kinect-azure z " + std::to_string(int(z)) + " facing");
  }
  const double t = 55 * kPi / 180;
  const Rendered r = render(tiltedPlane(600, t), m, kW, kH, kF);
  expectWithin5Percent(spreadOnPlane(r, 600, t, 0, azureAxial, azureLateral, scaleOf(m)),
                       "kinect-azure z 600 tilt 55");
}

// Kinect v1: every depth is f b / (k s) for an integer k (s = 1/8 of the sensor's pixel, f the
// sensor's focal length in its pixels); the spread is the quantization's (uniform over a step:
// s / sqrt(12) in disparity, z^2 / (f b) times that in depth) and the lateral shift's across the
// gradient, on a plane whose depths cross many steps.
TEST(Sensor, KinectV1DepthsLieOnQuantizedDisparityLevels) {
  const hs::SensorModel m = hs::loadSensor("kinect-v1");
  const double fb = kF * scaleOf(m) * 75, s = 0.125, lateral = 0.5 / scaleOf(m);
  const double t = 12 * kPi / 180;
  const Rendered r = render(tiltedPlane(600, t), m, kW, kH, kF);
  size_t valid = 0, off_level = 0;
  for (float z : r.sensor) {
    if (!(z > 0)) continue;
    ++valid;
    const double k = fb / (double(z) * s);
    off_level += std::fabs(k - std::nearbyint(k)) > 1e-3;
  }
  EXPECT_GT(valid, size_t(0.9 * kW * kH));
  EXPECT_EQ(off_level, 0u);
  // Predicted: per pixel, (z^2 / (f b))^2 (s^2 / 12 + sigma_d^2) + sigma_L^2 |grad z|^2.
  const double nx = std::sin(t), nz = -std::cos(t), c = nz * 600;
  double se = 0, sp = 0;
  size_t n = 0;
  for (int j = 8; j < kH - 8; ++j)
    for (int i = 8; i < kW - 8; ++i) {
      const size_t p = size_t(j) * kW + size_t(i);
      if (!(r.sensor[p] > 0)) continue;
      const double rx = (i + 0.5 - r.cam.cx) / kF, nr = nx * rx + nz, z = c / nr;
      const double gu = -z * z * nx / (kF * c), q = z * z / fb;
      se += (r.sensor[p] - z) * (r.sensor[p] - z);
      sp += q * q * (s * s / 12 + m.disparity_noise_px * m.disparity_noise_px) +
            lateral * lateral * gu * gu;
      ++n;
    }
  Spread spread;
  spread.pixels = n;
  spread.measured = std::sqrt(se / double(n));
  spread.predicted = std::sqrt(sp / double(n));
  expectWithin5Percent(spread, "kinect-v1 z 600 tilt 12");
}

// RealSense D435: depth RMS Z^2 sigma_d / (f B) (sigma_d 0.08 px; its 1/32-px steps add s^2/12).
TEST(Sensor, RealsenseAxialSpreadIsZSquaredSubpixelOverFocalBaseline) {
  const hs::SensorModel m = hs::loadSensor("realsense-d435");
  const double fb = kF * scaleOf(m) * 50, sd = 0.08, s = 1.0 / 32;
  for (double z : {400.0, 800.0}) {
    const Rendered r = render(tiltedPlane(z, 0), m, kW, kH, kF);
    const double q = z * z / fb; // facing the camera: z is the same at every pixel
    Spread spread =
        spreadOnPlane(r, z, 0, q * std::sqrt(sd * sd + s * s / 12), none, noLateral, 1.0);
    expectWithin5Percent(spread, "realsense-d435 z " + std::to_string(int(z)));
  }
}

// A step: the foreground plane (z_near) covers the image right of column u0, the background
// (z_far) fills it. With the second viewpoint at +b (x right), the background just left of the
// step is in the foreground's shadow, over b f (1/z_near - 1/z_far) pixels.
Scene step(double z_near, double z_far, double u0, double f, int w) {
  Scene s;
  const double x0 = (u0 - 0.5 * w) * z_near / f;
  const double big = 5000;
  const double fa[3] = {-big, -big, z_far}, fb[3] = {big, -big, z_far}, fc[3] = {big, big, z_far},
               fd[3] = {-big, big, z_far};
  s.quad(fa, fd, fc, fb);
  const double na[3] = {x0, -big, z_near}, nb[3] = {big, -big, z_near}, nc[3] = {big, big, z_near},
               nd[3] = {x0, big, z_near};
  s.quad(na, nd, nc, nb);
  return s;
}

// Invalid pixels run by run: the median over rows of the run of invalid pixels ending at (left
// of) column u0, and of the run starting at it (right of the step, on the foreground).
void runsAtStep(const Rendered& r, int u0, double& left, double& right) {
  std::vector<int> l, rr;
  for (int j = 10; j < r.maps.height - 10; ++j) {
    const float* row = &r.sensor[size_t(j) * size_t(r.maps.width)];
    int a = 0, b = 0;
    for (int i = u0 - 1; i >= 0 && !(row[i] > 0); --i) ++a;
    for (int i = u0; i < r.maps.width && !(row[i] > 0); ++i) ++b;
    l.push_back(a), rr.push_back(b);
  }
  std::sort(l.begin(), l.end());
  std::sort(rr.begin(), rr.end());
  left = l[l.size() / 2];
  right = rr[rr.size() / 2];
}

TEST(Sensor, ProjectorShadowBandMatchesTheBaselineParallax) {
  const int u0 = 300;
  for (double b : {75.0, 50.0}) {
    for (auto zz : {std::pair<double, double>{450, 700}, {500, 1200}}) {
      const double predicted = kF * b * (1 / zz.first - 1 / zz.second);
      hs::SensorModel shadow_only;
      shadow_only.name = "shadow";
      shadow_only.shadow_baseline_mm = b;
      const Rendered r = render(step(zz.first, zz.second, u0, kF, kW), shadow_only, kW, kH, kF);
      double left = 0, right = 0;
      runsAtStep(r, u0, left, right);
      std::printf("  b %.0f, z %.0f / %.0f: band %.0f px left of the step (predicted %.2f), %.0f "
                  "right\n",
                  b, zz.first, zz.second, left, predicted, right);
      EXPECT_NEAR(left, predicted, 1.0);
      EXPECT_EQ(right, 0);
      // The other side: a viewpoint at -b shadows nothing here (the step's left edge is the
      // foreground's, seen from the left it hides no background left of it).
      shadow_only.shadow_baseline_mm = -b;
      const Rendered other = render(step(zz.first, zz.second, u0, kF, kW), shadow_only, kW, kH, kF);
      runsAtStep(other, u0, left, right);
      EXPECT_EQ(left, 0);
      EXPECT_EQ(right, 0);
    }
  }
  // The presets: the band is on the predicted side, at least as wide (their windows and
  // shifts add a few pixels at the step), and the step's other side stays measured.
  for (const char* name : {"kinect-v1", "realsense-d435"}) {
    const hs::SensorModel m = hs::loadSensor(name);
    const double predicted = kF * m.shadow_baseline_mm * (1 / 450.0 - 1 / 700.0);
    const Rendered r = render(step(450, 700, u0, kF, kW), m, kW, kH, kF);
    double left = 0, right = 0;
    runsAtStep(r, u0, left, right);
    std::printf("  %s: band %.0f px left (predicted %.2f), %.0f right\n", name, left, predicted,
                right);
    EXPECT_GE(left, predicted - 1) << name;
    EXPECT_LE(left, predicted + 8) << name;
    EXPECT_LE(right, 5) << name;
  }
}

TEST(Sensor, FlyingPixelsDropOnlyAtStepsAboveTheThreshold) {
  hs::SensorModel m = hs::loadSensor("kinect-azure");
  m.lateral_px = 0; // the step's pixels exactly where the clean depth has them
  const int u0 = 240;
  for (double dz : {10.0, 14.0, 16.0, 100.0}) {
    const Rendered r = render(step(600, 600 + dz, u0, kF, kW), m, kW, kH, kF);
    size_t dropped_far = 0, dropped_at = 0, at = 0;
    for (int j = 2; j < kH - 2; ++j)
      for (int i = 2; i < kW - 2; ++i) {
        const bool invalid = !(r.sensor[size_t(j) * kW + size_t(i)] > 0);
        // The step sits between columns u0 - 1 and u0 (to within the near plane's rounding).
        if (i >= u0 - 2 && i <= u0 + 1) {
          at += i == u0 - 1 || i == u0;
          dropped_at += invalid && (i == u0 - 1 || i == u0);
        } else {
          dropped_far += invalid;
        }
      }
    std::printf("  step %.0f mm: %zu of %zu pixels at the step dropped, %zu elsewhere\n", dz,
                dropped_at, at, dropped_far);
    EXPECT_EQ(dropped_far, 0u) << dz;
    if (dz > m.flying_mm)
      EXPECT_EQ(dropped_at, at) << dz;
    else
      EXPECT_EQ(dropped_at, 0u) << dz;
  }
}

TEST(Sensor, EdgeFatteningSpreadsTheNearerDepthAcrossAStep) {
  hs::SensorModel m;
  m.name = "fat";
  m.fattening_px = 3;
  m.fattening_mm = 10;
  const int u0 = 240;
  const Rendered r = render(step(500, 800, u0, kF, kW), m, kW, kH, kF);
  for (int j = 5; j < kH - 5; j += 7) {
    const float* row = &r.sensor[size_t(j) * kW];
    for (int i = u0 - 6; i < u0 + 3; ++i) {
      const float want = i >= u0 - 3 ? 500.0f : 800.0f; // 3 px of the background take 500
      EXPECT_NEAR(row[i], want, 0.01) << "row " << j << " column " << i;
    }
  }
}

TEST(Sensor, NoiseIsCountedFromSeedPoseViewAndPixel) {
  const hs::SensorModel m = hs::loadSensor("nguyen");
  const Scene plane = tiltedPlane(700, 0.5);
  const Rendered a = render(plane, m, 64, 48, 60, 7, 3, 1);
  const Rendered b = render(plane, m, 64, 48, 60, 7, 3, 1);
  EXPECT_EQ(a.sensor, b.sensor);
  EXPECT_NE(a.sensor, render(plane, m, 64, 48, 60, 8, 3, 1).sensor); // seed
  EXPECT_NE(a.sensor, render(plane, m, 64, 48, 60, 7, 4, 1).sensor); // pose
  EXPECT_NE(a.sensor, render(plane, m, 64, 48, 60, 7, 3, 2).sensor); // view
  // Standard normal, streams independent: over 10^6 counters mean 0, variance 1, the fourth
  // moment 3 (the tails), two streams uncorrelated; P(|g| > 2) = 0.0455.
  double sum = 0, sq = 0, four = 0, ab = 0;
  size_t beyond2 = 0;
  const size_t n = 1000000;
  const uint64_t key = hs::sensorKey(1, 2, 3);
  for (size_t p = 0; p < n; ++p) {
    const double a = hs::sensorGaussian(key, p, 5), b = hs::sensorGaussian(key, p, 6);
    sum += a, sq += a * a, four += a * a * a * a, ab += a * b;
    beyond2 += std::fabs(a) > 2;
  }
  EXPECT_NEAR(sum / n, 0, 0.005);
  EXPECT_NEAR(sq / n, 1, 0.005);
  EXPECT_NEAR(four / n, 3, 0.03);
  EXPECT_NEAR(ab / n, 0, 0.005);
  EXPECT_NEAR(double(beyond2) / n, 0.0455, 0.001);
}

TEST(Sensor, NormalDrawsFollowTheNormalDistributionIntoTheTails) {
  // Kolmogorov-Smirnov distance of 10^6 draws from the standard normal CDF (the 0.1% critical
  // value is 1.95 / sqrt(n)), and the tails, where the draws take their rare paths (a layer's
  // wedge, the tail beyond r = 3.4426): P(|g| > t) = erfc(t / sqrt(2)) within 4 standard errors.
  const size_t n = 1000000;
  const uint64_t key = hs::sensorKey(9, 8, 7);
  std::vector<double> g(n);
  for (size_t p = 0; p < n; ++p) g[p] = hs::sensorGaussian(key, p, 1);
  std::sort(g.begin(), g.end());
  double ks = 0;
  for (size_t i = 0; i < n; ++i) {
    const double cdf = 0.5 * std::erfc(-g[i] / std::sqrt(2.0));
    ks = std::max({ks, std::fabs(cdf - double(i) / n), std::fabs(cdf - double(i + 1) / n)});
  }
  EXPECT_LT(ks, 1.95 / std::sqrt(double(n)));
  for (const double t : {1.0, 2.5, 3.0, 3.4426, 4.0, 4.5}) {
    const double expected = std::erfc(t / std::sqrt(2.0));
    const size_t beyond = size_t(g.end() - std::upper_bound(g.begin(), g.end(), t)) +
                          size_t(std::lower_bound(g.begin(), g.end(), -t) - g.begin());
    EXPECT_NEAR(double(beyond) / n, expected, 4 * std::sqrt(expected / n)) << "t = " << t;
  }
}

TEST(Sensor, RangeLimitsAndTheBackgroundAreInvalid) {
  const hs::SensorModel m = hs::loadSensor("kinect-v1"); // 400 .. 4000 mm
  const Rendered near = render(tiltedPlane(300, 0), m, 64, 48, 60);
  for (float z : near.sensor) EXPECT_EQ(z, 0.0f);
  Scene half;
  const double a[3] = {0, -5000, 1000}, b[3] = {5000, -5000, 1000}, c[3] = {5000, 5000, 1000},
               d[3] = {0, 5000, 1000};
  half.quad(a, d, c, b); // the right half of the view; the left is background
  const Rendered r = render(half, m, 64, 48, 60);
  for (int j = 0; j < 48; ++j)
    for (int i = 0; i < 28; ++i) EXPECT_EQ(r.sensor[size_t(j) * 64 + size_t(i)], 0.0f);
}

TEST(Sensor, BuiltInModelsAndIdeal) {
  const std::vector<std::string> names = hs::sensorNames();
  for (const char* want : {"ideal", "kinect-azure", "kinect-v1", "nguyen", "realsense-d435"})
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
  EXPECT_TRUE(hs::loadSensor("ideal").ideal());
  for (const std::string& n : names)
    if (n != "ideal") {
      EXPECT_FALSE(hs::loadSensor(n).ideal()) << n;
    }
  const hs::SensorModel v1 = hs::loadSensor("kinect-v1");
  EXPECT_EQ(v1.baseline_mm, 75);
  EXPECT_EQ(v1.disparity_step_px, 0.125);
  EXPECT_EQ(v1.window_px, 9);
  EXPECT_EQ(v1.lateral_px, 0.5);
  // Its JSON reads back to the same model.
  const hs::SensorModel again = hs::parseSensorJson(v1.json(), "json()");
  EXPECT_EQ(again.json(), v1.json());
}

void expectSensorError(const std::string& text, const std::string& key) {
  try {
    (void)hs::parseSensorJson(text, "sensor.json");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const hs::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("sensor.json"), std::string::npos) << what;
    EXPECT_NE(what.find(key), std::string::npos) << what << " (want " << key << ")";
  }
}

TEST(Sensor, BadSensorFilesNameTheKey) {
  expectSensorError("[1]", "top level");
  expectSensorError("{\"range_mm\": [0, 10]}", "name");
  expectSensorError("{\"name\": \"x\"}", "range_mm");
  expectSensorError("{\"name\": \"x\", \"range_mm\": [10, 5]}", "range_mm");
  expectSensorError("{\"name\": \"x\", \"range_mm\": [0, 10], \"colour\": 1}", "colour");
  expectSensorError("{\"name\": \"x\", \"range_mm\": [0, 10], \"lateral\": {\"sigma_px\": 1}}",
                    "lateral.angle_px");
  expectSensorError("{\"name\": \"x\", \"range_mm\": [0, 10], \"lateral\": {\"sigma_px\": -1, "
                    "\"angle_px\": 0}}",
                    "lateral.sigma_px");
  expectSensorError("{\"name\": \"x\", \"range_mm\": [0, 10], \"lateral\": {\"sigma_px\": \"1\", "
                    "\"angle_px\": 0}}",
                    "lateral.sigma_px");
  expectSensorError("{\"name\": \"x\", \"range_mm\": [0, 10], \"disparity\": {\"baseline_mm\": 0, "
                    "\"step_px\": 0.1, \"noise_px\": 0}}",
                    "disparity.baseline_mm");
  expectSensorError("{\"name\": \"x\", \"range_mm\": [0, 10], \"window\": {\"size_px\": 9, "
                    "\"dot_density\": 0.2, \"valid_fraction\": 0.8, \"inlier_px\": 0.1}}",
                    "window");
  expectSensorError("{\"name\": \"x\", \"range_mm\": [0, 10], \"disparity\": {\"baseline_mm\": 75, "
                    "\"step_px\": 0.1, \"noise_px\": 0}, \"window\": {\"size_px\": 8, "
                    "\"dot_density\": 0.2, \"valid_fraction\": 0.8, \"inlier_px\": 0.1}}",
                    "window.size_px");
  expectSensorError("{\"name\": \"x\", \"range_mm\": [0, 10], \"shadow\": {\"baseline_mm\": 0}}",
                    "shadow.baseline_mm");
  expectSensorError("{\"name\": \"x\", \"range_mm\": [0, 10], \"fattening\": {\"px\": 1.5, "
                    "\"min_step_mm\": 3}}",
                    "fattening.px");
  expectSensorError("{\"name\": \"x\", \"range_mm\": [0, 10], \"flying_pixels\": {}}",
                    "flying_pixels.threshold_mm");
  expectSensorError("{\"name\": \"x\", \"name\": \"y\", \"range_mm\": [0, 10]}", "name");
  EXPECT_THROW(hs::loadSensor("kinect-v9"), hs::Error);
  try {
    hs::loadSensor("kinect-v9");
  } catch (const hs::Error& e) {
    EXPECT_NE(std::string(e.what()).find("kinect-v1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(hs::loadSensor("/nonexistent/sensor.json"), hs::Error);
}

} // namespace
