// The software rasterizer against closed-form scenes (plane, sphere, cylinder), exact coverage
// rules (pixel-aligned squares, shared edges, a fan, a jittered triangulation), near-plane and
// guard-band clipping, and the hand in every preset against a brute-force ray caster.
#include "host/render/raster.h"

#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/render/camera.h"
#include "host/util/error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <vector>

namespace {

using Vec3 = std::array<double, 3>;

Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 normalized(const Vec3& a) {
  const double l = std::sqrt(dot(a, a));
  return {a[0] / l, a[1] / l, a[2] / l};
}
double degreesBetween(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(dot(normalized(a), normalized(b)), -1.0, 1.0)) * 180.0 / M_PI;
}

struct SceneMesh {
  std::vector<float> pos, nrm;
  std::vector<uint32_t> idx;
  std::vector<uint8_t> part;

  uint32_t addVertex(const Vec3& p, const Vec3& n, uint8_t part_id = 7) {
    for (int k = 0; k < 3; ++k) {
      pos.push_back(float(p[k]));
      nrm.push_back(float(n[k]));
    }
    part.push_back(part_id);
    return uint32_t(part.size() - 1);
  }
  void addTriangle(uint32_t a, uint32_t b, uint32_t c) { idx.insert(idx.end(), {a, b, c}); }
  size_t triangles() const { return idx.size() / 3; }
  void flip() {
    for (size_t t = 0; t < triangles(); ++t) std::swap(idx[t * 3 + 1], idx[t * 3 + 2]);
  }
};

// A grid surface f(s, t), s, t in [0, 1], ns x nt quads, two triangles each:
// (i,j)-(i,j+1)-(i+1,j+1) and (i,j)-(i+1,j+1)-(i+1,j), i along s, j along t; the geometric
// normal points along df/dt x df/ds.
SceneMesh gridSurface(int ns, int nt, const std::function<void(double, double, Vec3&, Vec3&)>& f,
                      uint8_t part_id = 7) {
  SceneMesh m;
  for (int i = 0; i <= ns; ++i)
    for (int j = 0; j <= nt; ++j) {
      Vec3 p, n;
      f(double(i) / ns, double(j) / nt, p, n);
      m.addVertex(p, n, part_id);
    }
  auto id = [&](int i, int j) { return uint32_t(i * (nt + 1) + j); };
  for (int i = 0; i < ns; ++i)
    for (int j = 0; j < nt; ++j) {
      m.addTriangle(id(i, j), id(i, j + 1), id(i + 1, j + 1));
      m.addTriangle(id(i, j), id(i + 1, j + 1), id(i + 1, j));
    }
  return m;
}

hs::Camera identityCamera(double f, int width, int height) {
  hs::Camera cam;
  cam.name = "test";
  cam.fx = cam.fy = f;
  cam.cx = 0.5 * width;
  cam.cy = 0.5 * height;
  cam.width = width;
  cam.height = height;
  cam.camera_from_hand = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  return cam;
}

void render(hs::RasterMaps& maps, const hs::Camera& cam, const SceneMesh& m, bool cull = true) {
  hs::RasterScratch scratch;
  hs::rasterize(maps, scratch, cam, m.pos.data(), m.nrm.data(), m.part.size(), m.idx.data(),
                m.triangles(), m.part.data(), cull);
}

// Ray through the centre of pixel (i, j) in camera space, scaled so that its z is 1 (then the
// ray parameter t is the depth Z).
Vec3 pixelRay(const hs::Camera& cam, double u, double v) {
  return {(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0};
}

Vec3 normalAt(const hs::RasterMaps& maps, int i, int j) {
  const float* n = &maps.normal[(size_t(j) * maps.width + i) * 3];
  return {n[0], n[1], n[2]};
}

// Every map entry is finite (depth may be +inf for background only), covered normals are unit.
void expectSaneMaps(const hs::RasterMaps& maps) {
  for (int j = 0; j < maps.height; ++j)
    for (int i = 0; i < maps.width; ++i) {
      const size_t p = size_t(j) * maps.width + i;
      const Vec3 n = normalAt(maps, i, j);
      if (maps.part[p] == 0) {
        ASSERT_TRUE(std::isinf(maps.depth[p]) && maps.depth[p] > 0) << i << "," << j;
        ASSERT_EQ(dot(n, n), 0.0) << i << "," << j;
      } else {
        ASSERT_TRUE(std::isfinite(maps.depth[p])) << i << "," << j;
        ASSERT_GE(maps.depth[p], hs::kNearMm * (1 - 1e-6)) << i << "," << j;
        ASSERT_NEAR(dot(n, n), 1.0, 1e-5) << i << "," << j;
      }
    }
}

// Möller-Trumbore in double: ray origin 0, direction dir; returns t (or -1) and barycentrics.
// `slack` > 0 accepts hits up to that far outside the triangle in barycentric terms.
double rayTriangle(const Vec3& dir, const Vec3& a, const Vec3& b, const Vec3& c, double& bu,
                   double& bv, double slack = 0) {
  const Vec3 e1 = sub(b, a), e2 = sub(c, a);
  const Vec3 p = cross(dir, e2);
  const double det = dot(e1, p);
  if (std::fabs(det) < 1e-15) return -1;
  const Vec3 tv = {-a[0], -a[1], -a[2]};
  bu = dot(tv, p) / det;
  if (bu < -slack || bu > 1 + slack) return -1;
  const Vec3 q = cross(tv, e1);
  bv = dot(dir, q) / det;
  if (bv < -slack || bu + bv > 1 + slack) return -1;
  return dot(e2, q) / det;
}

// ---------------------------------------------------------------------------------------------
// Closed-form scenes.

TEST(Raster, PlaneDepthAndNormalMatchRayPlane) {
  const hs::Camera cam = identityCamera(150, 96, 80);
  const Vec3 n_out = normalized({0.3, -0.4, -1.0}); // tilted 27 deg, facing the camera
  const Vec3 p0 = {10, -5, 300};
  const Vec3 ea = normalized(cross(n_out, {0, 1, 0}));
  const Vec3 eb = cross(ea, n_out); // eb x ea = n_out: front faces toward the camera
  const double half = 600;          // covers the whole frustum
  SceneMesh plane = gridSurface(60, 60, [&](double s, double t, Vec3& p, Vec3& n) {
    for (int k = 0; k < 3; ++k)
      p[k] = p0[k] + (2 * s - 1) * half * ea[k] + (2 * t - 1) * half * eb[k];
    n = n_out;
  });
  // The far corners lie behind the camera: the clipped triangles must join the others without
  // cracks (every pixel covered below).
  float min_z = 1e9f;
  for (size_t v = 2; v < plane.pos.size(); v += 3) min_z = std::min(min_z, plane.pos[v]);
  ASSERT_LT(min_z, hs::kNearMm);
  for (bool cull : {true, false}) {
    hs::RasterMaps maps;
    render(maps, cam, plane, cull);
    expectSaneMaps(maps);
    double worst = 0;
    for (int j = 0; j < cam.height; ++j)
      for (int i = 0; i < cam.width; ++i) {
        const size_t p = size_t(j) * cam.width + i;
        ASSERT_EQ(maps.part[p], 7u) << "pixel " << i << "," << j << " not covered";
        const Vec3 r = pixelRay(cam, i + 0.5, j + 0.5);
        const double z = dot(n_out, p0) / dot(n_out, r); // ray-plane: t with r_z = 1
        worst = std::max(worst, std::fabs(maps.depth[p] - z) / z);
        // Constant vertex normals interpolate to themselves: float rounding only.
        const Vec3 nr = normalAt(maps, i, j);
        for (int k = 0; k < 3; ++k) ASSERT_NEAR(nr[k], n_out[k], 1e-5);
      }
    // Float interpolation of 1/z and 1/256 px vertex snapping: ~1e-6 relative; 1e-4 allowed
    // (the brief asks for 1e-3).
    EXPECT_LT(worst, 1e-4) << "cull " << cull;
  }
}

TEST(Raster, SphereDepthWithinTessellationBoundAndNormals) {
  const hs::Camera cam = identityCamera(300, 128, 120);
  const Vec3 c = {5, -8, 250};
  const double radius = 60;
  const int n_lat = 96, n_lon = 192;
  SceneMesh sphere = gridSurface(n_lat, n_lon, [&](double s, double t, Vec3& p, Vec3& n) {
    const double theta = s * M_PI, phi = t * 2 * M_PI;
    n = {std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi)};
    for (int k = 0; k < 3; ++k) p[k] = c[k] + radius * n[k];
  });
  // The facets are inscribed: every facet point lies within radius * (1 - cos(alpha)) inside
  // the sphere, alpha = half the angular diagonal of a grid quad.
  const double alpha = 0.5 * std::hypot(M_PI / n_lat, 2 * M_PI / n_lon);
  const double sagitta = radius * (1 - std::cos(alpha));
  hs::RasterMaps maps;
  render(maps, cam, sphere);
  expectSaneMaps(maps);
  int checked = 0;
  double worst_normal = 0;
  for (int j = 0; j < cam.height; j += 3)
    for (int i = 0; i < cam.width; i += 3) {
      const Vec3 r = pixelRay(cam, i + 0.5, j + 0.5);
      const double rc = dot(r, c), rr = dot(r, r);
      const double miss2 = dot(c, c) - rc * rc / rr; // squared distance of the ray from c
      const size_t p = size_t(j) * cam.width + i;
      if (miss2 > 0.9 * 0.9 * radius * radius) {
        if (miss2 > 1.05 * 1.05 * radius * radius) {
          EXPECT_EQ(maps.part[p], 0u) << i << "," << j;
        }
        continue;
      }
      ASSERT_EQ(maps.part[p], 7u) << i << "," << j;
      const double t = (rc - std::sqrt(rc * rc - rr * (dot(c, c) - radius * radius))) / rr;
      const Vec3 hit = {t * r[0], t * r[1], t * r[2]};
      const Vec3 normal = normalized(sub(hit, c));
      // Depth error along the ray: sagitta / cos(incidence) (>= 0.436 here), plus 0.01 mm for
      // float and the 1/256 px snapping; the facet is never in front of the sphere.
      const double cos_inc = -dot(normalized(r), normal);
      const double bound = sagitta / cos_inc + 0.01;
      EXPECT_GT(maps.depth[p], t - 0.01) << i << "," << j;
      EXPECT_LT(maps.depth[p], t + bound) << i << "," << j;
      worst_normal = std::max(worst_normal, degreesBetween(normalAt(maps, i, j), normal));
      ++checked;
    }
  EXPECT_GT(checked, 300);
  // Interpolated analytic vertex normals point from c to the facet point: the only error is the
  // facet-to-sphere offset seen from c (< 0.05 deg); 0.5 deg allowed.
  EXPECT_LT(worst_normal, 0.5);
}

TEST(Raster, CylinderDepthWithinTessellationBoundAndNormals) {
  const hs::Camera cam = identityCamera(250, 112, 128);
  const Vec3 c = {-10, 0, 260};
  const double radius = 45, half_height = 70;
  const int n_around = 192;
  // Open tube along y; s around, t along the axis: df/dt x df/ds points outward.
  SceneMesh tube = gridSurface(n_around, 20, [&](double s, double t, Vec3& p, Vec3& n) {
    const double phi = s * 2 * M_PI;
    n = {std::cos(phi), 0, std::sin(phi)};
    p = {c[0] + radius * n[0], c[1] + (2 * t - 1) * half_height, c[2] + radius * n[2]};
  });
  const double sagitta = radius * (1 - std::cos(M_PI / n_around));
  for (bool cull : {true, false}) {
    hs::RasterMaps maps;
    render(maps, cam, tube, cull);
    expectSaneMaps(maps);
    int checked = 0;
    double worst_normal = 0;
    for (int j = 0; j < cam.height; j += 2)
      for (int i = 0; i < cam.width; i += 2) {
        const Vec3 r = pixelRay(cam, i + 0.5, j + 0.5);
        // (t rx - cx)^2 + (t - cz)^2 = R^2.
        const double qa = r[0] * r[0] + 1, qb = -2 * (r[0] * c[0] + c[2]),
                     qc = c[0] * c[0] + c[2] * c[2] - radius * radius;
        const double miss = std::fabs(r[0] * c[2] - c[0]) / std::sqrt(qa); // xz distance
        if (miss > 0.9 * radius) continue;
        const double t = (-qb - std::sqrt(qb * qb - 4 * qa * qc)) / (2 * qa);
        if (std::fabs(t * r[1]) > 0.8 * half_height) continue;
        const size_t p = size_t(j) * cam.width + i;
        ASSERT_EQ(maps.part[p], 7u) << i << "," << j;
        const Vec3 normal = {(t * r[0] - c[0]) / radius, 0, (t - c[2]) / radius};
        // As for the sphere, in the xz plane: cos(incidence) >= 0.436 for miss <= 0.9 R.
        const double cos_inc = std::sqrt(1 - (miss / radius) * (miss / radius));
        EXPECT_GT(maps.depth[p], t - 0.01) << i << "," << j;
        EXPECT_LT(maps.depth[p], t + sagitta / cos_inc + 0.01) << i << "," << j;
        worst_normal = std::max(worst_normal, degreesBetween(normalAt(maps, i, j), normal));
        ++checked;
      }
    EXPECT_GT(checked, 500);
    EXPECT_LT(worst_normal, 0.5) << "cull " << cull;
  }
}

// ---------------------------------------------------------------------------------------------
// Coverage: exact pixel counts, no double coverage, no cracks.

// The camera maps hand (x, y) at z = 64 to pixel (x + 32, y + 32) exactly (up to snapping).
const hs::Camera& coverageCamera() {
  static const hs::Camera cam = identityCamera(64, 64, 64);
  return cam;
}

// Grid of nx x ny quads over pixel rectangle [u0, u1] x [v0, v1] in the z = 64 plane, facing
// the camera; `jitter` moves interior vertices by up to that many pixels.
SceneMesh pixelGrid(int nx, int ny, double u0, double u1, double v0, double v1, double jitter = 0,
                    unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-jitter, jitter);
  return gridSurface(nx, ny, [&](double s, double t, Vec3& p, Vec3& n) {
    double u = u0 + s * (u1 - u0), v = v0 + t * (v1 - v0);
    const bool interior = s > 0 && s < 1 && t > 0 && t < 1;
    if (interior && jitter > 0) {
      u += uni(rng);
      v += uni(rng);
    }
    p = {u - 32, v - 32, 64}; // df/dt x df/ds = y x x = -z: toward the camera
    n = {0, 0, -1};
  });
}

// How many triangles cover each pixel, each triangle rendered alone into its own maps.
std::vector<int> coverageCount(const hs::Camera& cam, const SceneMesh& m, bool cull = true) {
  std::vector<int> count(size_t(cam.width) * cam.height, 0);
  hs::RasterMaps maps;
  hs::RasterScratch scratch;
  for (size_t t = 0; t < m.triangles(); ++t) {
    hs::rasterize(maps, scratch, cam, m.pos.data(), m.nrm.data(), m.part.size(), &m.idx[t * 3], 1,
                  m.part.data(), cull);
    for (size_t p = 0; p < count.size(); ++p) count[p] += maps.part[p] != 0;
  }
  return count;
}

// Expect each pixel whose centre lies in [u0, u1) x [v0, v1) covered exactly once, others never
// (top-left rule: the left and top edges of the square are in, the right and bottom out), both
// per triangle and for the whole mesh.
void expectExactRectangle(const SceneMesh& m, double u0, double u1, double v0, double v1,
                          bool cull = true) {
  const hs::Camera& cam = coverageCamera();
  const std::vector<int> count = coverageCount(cam, m, cull);
  hs::RasterMaps maps;
  render(maps, cam, m, cull);
  int covered = 0, expected_total = 0;
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i) {
      const double u = i + 0.5, v = j + 0.5;
      const int expected = (u >= u0 && u < u1 && v >= v0 && v < v1) ? 1 : 0;
      const size_t p = size_t(j) * cam.width + i;
      ASSERT_EQ(count[p], expected) << "pixel " << i << "," << j;
      ASSERT_EQ(maps.part[p] != 0, expected == 1) << "pixel " << i << "," << j;
      covered += maps.part[p] != 0;
      expected_total += expected;
    }
  EXPECT_EQ(covered, expected_total);
}

TEST(Raster, SquareTwoTrianglesCoversExactPixelArea) {
  // Corners on pixel corners: 20 x 28 = 560 pixels.
  expectExactRectangle(pixelGrid(1, 1, 10, 30, 12, 40), 10, 30, 12, 40);
  // Corners on pixel centres: every edge passes through a row/column of centres.
  expectExactRectangle(pixelGrid(1, 1, 10.5, 30.5, 12.5, 40.5), 10.5, 30.5, 12.5, 40.5);
  // Fractional corners: 21 x 28 centres inside.
  expectExactRectangle(pixelGrid(1, 1, 10.25, 30.75, 12.5, 40.5), 10.25, 30.75, 12.5, 40.5);
}

TEST(Raster, SquareGrid20x20SharedEdgesCoveredOnce) {
  // 1 px quads with every edge through pixel centres.
  expectExactRectangle(pixelGrid(20, 20, 10.5, 30.5, 12.5, 32.5), 10.5, 30.5, 12.5, 32.5);
  // 2 px quads: the diagonals pass through pixel centres too.
  expectExactRectangle(pixelGrid(20, 20, 10.5, 50.5, 12.5, 52.5), 10.5, 50.5, 12.5, 52.5);
  // Back faces drawn when not culled: same coverage.
  SceneMesh back = pixelGrid(20, 20, 10.5, 50.5, 12.5, 52.5);
  back.flip();
  expectExactRectangle(back, 10.5, 50.5, 12.5, 52.5, /*cull=*/false);
  // ...and culled when asked.
  hs::RasterMaps maps;
  render(maps, coverageCamera(), back, true);
  EXPECT_EQ(std::count(maps.part.begin(), maps.part.end(), 0u), long(maps.part.size()));
}

TEST(Raster, JitteredTriangulationHasNoCracksOrOverlaps) {
  for (unsigned seed : {1u, 2u, 3u})
    expectExactRectangle(pixelGrid(12, 12, 8.5, 56.5, 8.5, 56.5, 1.5, seed), 8.5, 56.5, 8.5, 56.5);
}

TEST(Raster, FanAroundPixelCentreCoversEachPixelOnce) {
  const hs::Camera& cam = coverageCamera();
  const double cu = 30.5, cv = 30.5; // a pixel centre
  // Rim, clockwise on screen (y down) seen from the camera = counter-clockwise about -z:
  // axis and diagonal spokes run through pixel centres, the others do not.
  std::vector<std::array<double, 2>> rim;
  for (int k = 0; k < 16; ++k) {
    const double a = -2 * M_PI * k / 16;
    double du = 12 * std::cos(a), dv = 12 * std::sin(a);
    if (k % 2 == 0) du = std::round(du), dv = std::round(dv);
    rim.push_back({du, dv});
  }
  SceneMesh fan;
  const uint32_t centre = fan.addVertex({cu - 32, cv - 32, 64}, {0, 0, -1});
  for (auto& r : rim) fan.addVertex({cu + r[0] - 32, cv + r[1] - 32, 64}, {0, 0, -1});
  for (uint32_t k = 0; k < 16; ++k) fan.addTriangle(centre, 1 + k, 1 + (k + 1) % 16);
  const std::vector<int> count = coverageCount(cam, fan);
  hs::RasterMaps maps;
  render(maps, cam, fan);
  // Signed distance (px) of a point from the fan's triangles: > 0 inside one.
  auto inside = [&](double u, double v) {
    double best = -1e9;
    for (int k = 0; k < 16; ++k) {
      const double p[3][2] = {{cu, cv},
                              {cu + rim[k][0], cv + rim[k][1]},
                              {cu + rim[(k + 1) % 16][0], cv + rim[(k + 1) % 16][1]}};
      double d = 1e9;
      for (int e = 0; e < 3; ++e) {
        const double* a = p[e];
        const double* b = p[(e + 1) % 3];
        const double ex = b[0] - a[0], ey = b[1] - a[1];
        // Screen winding is clockwise in y-down coordinates: inside is to the right... test both
        // orientations by taking the sign that makes the third vertex positive.
        const double* c = p[(e + 2) % 3];
        const double side = ex * (c[1] - a[1]) - ey * (c[0] - a[0]) > 0 ? 1 : -1;
        d = std::min(d, side * (ex * (v - a[1]) - ey * (u - a[0])) / std::hypot(ex, ey));
      }
      best = std::max(best, d);
    }
    return best;
  };
  int covered = 0, total = 0;
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i) {
      const size_t p = size_t(j) * cam.width + i;
      ASSERT_LE(count[p], 1) << "pixel " << i << "," << j << " covered twice";
      ASSERT_EQ(count[p], int(maps.part[p] != 0)) << i << "," << j;
      const double d = inside(i + 0.5, j + 0.5);
      if (d > 1e-3) {
        EXPECT_EQ(count[p], 1) << "crack at " << i << "," << j;
      }
      if (d < -1e-3) {
        EXPECT_EQ(count[p], 0) << "outside " << i << "," << j;
      }
      covered += count[p];
      total += maps.part[p] != 0;
    }
  EXPECT_EQ(count[size_t(30) * cam.width + 30], 1); // the shared vertex's pixel, exactly once
  EXPECT_EQ(covered, total);
  EXPECT_GT(covered, 400); // ~ pi 12^2
}

TEST(Raster, DegenerateAndEmptyInput) {
  const hs::Camera& cam = coverageCamera();
  SceneMesh m;
  m.addVertex({0, 0, 64}, {0, 0, -1});
  m.addVertex({5, 0, 64}, {0, 0, -1});
  m.addVertex({10, 0, 64}, {0, 0, -1}); // collinear: zero area
  m.addTriangle(0, 1, 2);
  m.addTriangle(0, 0, 0);
  hs::RasterMaps maps;
  render(maps, cam, m, false);
  EXPECT_EQ(std::count(maps.part.begin(), maps.part.end(), 0u), long(maps.part.size()));
  expectSaneMaps(maps);
  hs::RasterScratch scratch;
  hs::rasterize(maps, scratch, cam, nullptr, nullptr, 0, nullptr, 0, nullptr);
  EXPECT_EQ(maps.width, 64);
  EXPECT_EQ(maps.depth.size(), 64u * 64u);
  expectSaneMaps(maps);
  const uint32_t bad[3] = {0, 1, 3};
  EXPECT_THROW(
      hs::rasterize(maps, scratch, cam, m.pos.data(), m.nrm.data(), 3, bad, 1, m.part.data()),
      hs::Error);
  hs::Camera zero = cam;
  zero.width = 0;
  EXPECT_THROW(render(maps, zero, m), hs::Error);
}

TEST(Raster, MapsResizeClearsToBackground) {
  hs::RasterMaps maps;
  maps.resize(7, 5);
  EXPECT_EQ(maps.depth.size(), 35u);
  EXPECT_EQ(maps.normal.size(), 105u);
  EXPECT_EQ(maps.part.size(), 35u);
  maps.depth[3] = 1;
  maps.normal[4] = 1;
  maps.part[6] = 2;
  maps.clear();
  expectSaneMaps(maps);
  EXPECT_TRUE(std::isinf(maps.depth[3]));
}

TEST(Raster, NoReallocationOnceWarm) {
  // A plane crossing the near plane, so the clipper's camera-space copies are in use too.
  const hs::Camera cam = identityCamera(100, 64, 64);
  SceneMesh m = gridSurface(10, 10, [&](double s, double t, Vec3& p, Vec3& n) {
    p = {(2 * s - 1) * 200, (2 * t - 1) * 200, 20 + 30 * (2 * t - 1)};
    n = {0, 0, -1};
  });
  hs::RasterMaps maps;
  hs::RasterScratch scratch;
  auto pointers = [&] {
    return std::vector<const void*>{
        maps.depth.data(),         maps.normal.data(),    maps.part.data(),    scratch.cam.data(),
        scratch.cam_normal.data(), scratch.screen.data(), scratch.attr.data(), scratch.keep.data()};
  };
  auto draw = [&] {
    hs::rasterize(maps, scratch, cam, m.pos.data(), m.nrm.data(), m.part.size(), m.idx.data(),
                  m.triangles(), m.part.data(), false);
  };
  draw();
  EXPECT_EQ(scratch.cam.size(), m.pos.size()); // the clipper ran
  const std::vector<const void*> first = pointers();
  draw();
  EXPECT_EQ(pointers(), first);
}

// ---------------------------------------------------------------------------------------------
// Clipping.

// Compare a rendering of one triangle with exact ray casting, at pixels whose 3x3 neighbourhood
// agrees on hit / miss (so no pixel within ~1 px of an edge or of the near-plane cut).
void expectMatchesRayCast(const hs::Camera& cam, const SceneMesh& m, bool cull, int min_covered) {
  hs::RasterMaps maps;
  render(maps, cam, m, cull);
  expectSaneMaps(maps);
  const Vec3 a = {m.pos[0], m.pos[1], m.pos[2]}, b = {m.pos[3], m.pos[4], m.pos[5]},
             c = {m.pos[6], m.pos[7], m.pos[8]};
  auto cast = [&](double u, double v) {
    double bu, bv;
    const double t = rayTriangle(pixelRay(cam, u, v), a, b, c, bu, bv);
    return t >= hs::kNearMm ? t : -1.0; // z = t: visible only in front of the near plane
  };
  int covered = 0;
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i) {
      const double t = cast(i + 0.5, j + 0.5);
      bool agree = true;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di)
          agree = agree && (cast(i + 0.5 + di, j + 0.5 + dj) > 0) == (t > 0);
      if (!agree) continue;
      const size_t p = size_t(j) * cam.width + i;
      if (t > 0) {
        ASSERT_EQ(maps.part[p], 7u) << i << "," << j;
        EXPECT_NEAR(maps.depth[p], t, 1e-4 * t) << i << "," << j; // float: ~1e-6 relative
        ++covered;
      } else {
        ASSERT_EQ(maps.part[p], 0u) << "garbage at " << i << "," << j;
      }
    }
  EXPECT_GE(covered, min_covered);
}

SceneMesh oneTriangle(const Vec3& a, const Vec3& b, const Vec3& c) {
  SceneMesh m;
  const Vec3 n = normalized(cross(sub(b, a), sub(c, a)));
  m.addVertex(a, n);
  m.addVertex(b, n);
  m.addVertex(c, n);
  m.addTriangle(0, 1, 2);
  return m;
}

TEST(Raster, NearPlaneClippingRendersOnlyTheVisiblePart) {
  const hs::Camera cam = identityCamera(50, 64, 64);
  // One vertex behind the near plane (clipped to a quad, two triangles).
  const SceneMesh quad = oneTriangle({-20, -15, -10}, {25, -10, 30}, {0, 20, 25});
  // Two vertices behind (one triangle left).
  const SceneMesh tri = oneTriangle({-20, -15, -10}, {25, -10, 0.5}, {0, 20, 25});
  // A vertex exactly at the camera centre plane and one far behind it.
  const SceneMesh at_zero = oneTriangle({-20, -15, 0}, {25, -10, 30}, {0, 20, -1e6});
  // A vertex exactly on the near plane.
  const SceneMesh on_near = oneTriangle({-20, -15, hs::kNearMm}, {25, -10, 30}, {0, 20, 25});
  for (const SceneMesh* m : {&quad, &tri, &at_zero, &on_near}) {
    SceneMesh flipped = *m;
    flipped.flip();
    // Whichever winding faces the camera renders with culling; both render without it.
    hs::RasterMaps maps_a, maps_b;
    render(maps_a, cam, *m, true);
    render(maps_b, cam, flipped, true);
    const long a =
        long(maps_a.part.size()) - std::count(maps_a.part.begin(), maps_a.part.end(), 0u);
    const long b =
        long(maps_b.part.size()) - std::count(maps_b.part.begin(), maps_b.part.end(), 0u);
    EXPECT_TRUE((a == 0) != (b == 0)) << a << " " << b;
    expectMatchesRayCast(cam, *m, false, 20);
    expectMatchesRayCast(cam, flipped, false, 20);
    expectMatchesRayCast(cam, a > 0 ? *m : flipped, true, 20);
  }
  // Entirely behind the near plane: nothing.
  const SceneMesh behind = oneTriangle({-20, -15, 0.5}, {25, -10, -30}, {0, 20, 0.99});
  hs::RasterMaps maps;
  render(maps, cam, behind, false);
  EXPECT_EQ(std::count(maps.part.begin(), maps.part.end(), 0u), long(maps.part.size()));
}

TEST(Raster, GuardBandClippingOfHugeTriangle) {
  // Vertices millions of pixels off-screen; the plane is tilted so depth varies.
  const hs::Camera cam = identityCamera(100, 80, 60);
  const SceneMesh huge =
      oneTriangle({-1e7, -1e7, 50 + 1e5}, {1e7, -1e7, 50 + 1e5}, {0, 1e7, 50 - 1e5});
  SceneMesh front = huge;
  hs::RasterMaps probe;
  render(probe, cam, front, true);
  if (std::count(probe.part.begin(), probe.part.end(), 0u) == long(probe.part.size())) front.flip();
  hs::RasterMaps maps;
  render(maps, cam, front, true);
  expectSaneMaps(maps);
  const Vec3 a = {front.pos[0], front.pos[1], front.pos[2]};
  const Vec3 n = normalized(cross(sub({front.pos[3], front.pos[4], front.pos[5]}, a),
                                  sub({front.pos[6], front.pos[7], front.pos[8]}, a)));
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i) {
      const size_t p = size_t(j) * cam.width + i;
      ASSERT_EQ(maps.part[p], 7u) << i << "," << j;
      const double z = dot(n, a) / dot(n, pixelRay(cam, i + 0.5, j + 0.5));
      ASSERT_NEAR(maps.depth[p], z, 1e-3 * z) << i << "," << j;
    }
}

TEST(Raster, NonFiniteVerticesDrawNothing) {
  const hs::Camera& cam = coverageCamera();
  SceneMesh m = pixelGrid(2, 2, 10.5, 30.5, 10.5, 30.5);
  m.pos[4 * 3] = std::numeric_limits<float>::quiet_NaN(); // the centre vertex
  hs::RasterMaps maps;
  render(maps, cam, m);
  expectSaneMaps(maps);
  // The 6 triangles touching the NaN vertex are dropped; the 2 others still render, and
  // nothing lands outside the square.
  int covered = 0;
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i)
      if (maps.part[size_t(j) * cam.width + i]) {
        EXPECT_TRUE(i >= 10 && i < 30 && j >= 10 && j < 30) << i << "," << j;
        ++covered;
      }
  EXPECT_GT(covered, 50); // two half-quads of 10 x 10 px: ~2 x 50
  EXPECT_LT(covered, 120);
}

// ---------------------------------------------------------------------------------------------
// The hand.

struct HandMesh {
  std::vector<float> pos, nrm;
};

HandMesh handMesh(const hs::HandProfile& prof, const hs::Topology& topo, double rx, double ry,
                  double rz) {
  float pose[HS_NUM_DOFS];
  std::copy(prof.rest.begin(), prof.rest.end(), pose);
  pose[HS_DOF_ROT_X] = float(rx);
  pose[HS_DOF_ROT_X + 1] = float(ry);
  pose[HS_DOF_ROT_X + 2] = float(rz);
  hs::PosedBatch hand = hs::posedMesh(prof, topo, pose);
  HandMesh m;
  m.pos = std::move(hand.positions);
  m.nrm = std::move(hand.normals);
  return m;
}

TEST(Raster, HandInEveryPresetMatchesBruteForceRayCasting) {
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::Topology topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
  const double rotations[][3] = {{0, 0, 0},  {30, 0, 0},     {0, -30, 0},
                                 {0, 0, 30}, {-30, 30, -30}, {20, -25, 15}};
  hs::RasterMaps maps;
  hs::RasterScratch scratch;
  double worst_depth = 0, worst_normal = 0;
  std::string coverage_log;
  for (const auto& rot : rotations) {
    const HandMesh hand = handMesh(prof, topo, rot[0], rot[1], rot[2]);
    for (const std::string& name : hs::cameraPresetNames()) {
      SCOPED_TRACE(name + " rot " + std::to_string(rot[0]) + "," + std::to_string(rot[1]) + "," +
                   std::to_string(rot[2]));
      const hs::Camera cam = hs::presetCamera(name, 256, 256);
      hs::rasterize(maps, scratch, cam, hand.pos.data(), hand.nrm.data(), topo.vertex_count,
                    topo.indices.data(), topo.triangle_count, topo.part_ids.data());
      expectSaneMaps(maps);
      // Mask: non-empty, and the hand (its forearm stub aside: the presets frame the hand to
      // the wrist) inside the image with a margin (the presets leave >= 12% for +-30 deg; 8%
      // asked here).
      int i0 = 256, i1 = -1, j0 = 256, j1 = -1, covered = 0;
      const size_t forearm =
          size_t(std::find(hs::partNames().begin(), hs::partNames().end(), std::string("forearm")) -
                 hs::partNames().begin());
      for (int j = 0; j < 256; ++j)
        for (int i = 0; i < 256; ++i)
          if (maps.part[size_t(j) * 256 + i] && maps.part[size_t(j) * 256 + i] != forearm) {
            i0 = std::min(i0, i), i1 = std::max(i1, i), j0 = std::min(j0, j), j1 = std::max(j1, j);
            ++covered;
          }
      // ~1,900 (thumb) to ~6,000 (back) pixels at rest: framing +-30 deg about the wrist
      // leaves the rest hand at ~40% of the image width.
      ASSERT_GT(covered, 1000);
      coverage_log += name + ":" + std::to_string(covered) + " ";
      const int margin = int(0.08 * 256);
      EXPECT_GE(i0, margin);
      EXPECT_GE(j0, margin);
      EXPECT_LT(i1, 256 - margin);
      EXPECT_LT(j1, 256 - margin);

      // Camera-space triangles in double for the reference.
      std::vector<Vec3> cpos(topo.vertex_count), cnrm(topo.vertex_count);
      for (size_t v = 0; v < topo.vertex_count; ++v) {
        const double p[3] = {hand.pos[v * 3], hand.pos[v * 3 + 1], hand.pos[v * 3 + 2]};
        cpos[v] = cam.toCamera(p);
        const auto& m = cam.camera_from_hand;
        for (int r = 0; r < 3; ++r)
          cnrm[v][r] = m[r * 4] * hand.nrm[v * 3] + m[r * 4 + 1] * hand.nrm[v * 3 + 1] +
                       m[r * 4 + 2] * hand.nrm[v * 3 + 2];
      }
      // Interior pixels: covered, 4-neighbours covered, neighbour depths within 1 mm.
      std::vector<std::array<int, 2>> interior;
      for (int j = 1; j < 255; ++j)
        for (int i = 1; i < 255; ++i) {
          const size_t p = size_t(j) * 256 + i;
          const float d = maps.depth[p];
          bool ok = maps.part[p] != 0;
          for (size_t q : {p - 1, p + 1, p - 256, p + 256})
            ok = ok && maps.part[q] != 0 && std::fabs(maps.depth[q] - d) < 1.0f;
          if (ok) interior.push_back({i, j});
        }
      // Enough pixels for the comparison to mean something. The tips view is mostly steep
      // (end-on fingers, the thick default hand's palm behind them): 36 interior pixels at
      // rot -30, 30, -30, about 100 elsewhere.
      ASSERT_GT(interior.size(), 25u);
      const size_t stride = std::max<size_t>(1, interior.size() / 200);
      for (size_t s = 0; s < interior.size(); s += stride) {
        const int i = interior[s][0], j = interior[s][1];
        const size_t p = size_t(j) * 256 + i;
        const Vec3 dir = pixelRay(cam, i + 0.5, j + 0.5);
        // Nearest hit overall and per part (to skip part checks where two parts coincide).
        double best = 1e30, bu_best = 0, bv_best = 0;
        size_t best_tri = 0;
        std::vector<double> nearest_of_part(256, 1e30);
        for (size_t t = 0; t < topo.triangle_count; ++t) {
          const uint32_t* tri = &topo.indices[t * 3];
          double bu, bv;
          // Per part with a slack of 0.02 (~0.05 px on these triangles, >> the 1/512 px of
          // snapping): a pixel centre on a part boundary counts for both parts.
          const double zs =
              rayTriangle(dir, cpos[tri[0]], cpos[tri[1]], cpos[tri[2]], bu, bv, 0.02);
          if (zs <= 0) continue;
          double& np = nearest_of_part[topo.part_ids[tri[0]]];
          np = std::min(np, zs);
          const double z = rayTriangle(dir, cpos[tri[0]], cpos[tri[1]], cpos[tri[2]], bu, bv);
          if (z > 0 && z < best) best = z, bu_best = bu, bv_best = bv, best_tri = t;
        }
        const uint8_t best_part = topo.part_ids[topo.indices[best_tri * 3]];
        double second_other_part = 1e30;
        for (size_t q = 0; q < nearest_of_part.size(); ++q)
          if (q != best_part) second_other_part = std::min(second_other_part, nearest_of_part[q]);
        ASSERT_LT(best, 1e30) << "ray of pixel " << i << "," << j << " hits nothing";
        // Float transform + 1/256 px snapping on slopes < 1 mm/px: ~0.005 mm; 0.02 mm allowed.
        const double err = std::fabs(maps.depth[p] - best);
        EXPECT_LT(err, 0.02) << "pixel " << i << "," << j;
        worst_depth = std::max(worst_depth, err);
        const uint32_t* tri = &topo.indices[best_tri * 3];
        if (second_other_part - best > 0.5) {
          EXPECT_EQ(maps.part[p], topo.part_ids[tri[0]]) << "pixel " << i << "," << j;
        }
        Vec3 n;
        for (int k = 0; k < 3; ++k)
          n[k] = (1 - bu_best - bv_best) * cnrm[tri[0]][k] + bu_best * cnrm[tri[1]][k] +
                 bv_best * cnrm[tri[2]][k];
        const double dn = degreesBetween(normalAt(maps, i, j), n);
        // Perspective-correct interpolation equals 3-D barycentric interpolation; snapping
        // moves the barycentrics by ~1e-3 on these 1-3 px triangles: 0.5 deg allowed.
        EXPECT_LT(dn, 0.5) << "pixel " << i << "," << j;
        worst_normal = std::max(worst_normal, dn);
      }
    }
  }
  RecordProperty("worst_depth_mm", std::to_string(worst_depth));
  RecordProperty("worst_normal_deg", std::to_string(worst_normal));
  std::printf("covered pixels: %s\n", coverage_log.c_str());
  std::printf("hand vs ray casting: worst depth %.5f mm, worst normal %.4f deg\n", worst_depth,
              worst_normal);
}

TEST(Raster, HandCullingDoesNotChangeTheMaps) {
  // The hand is closed, so every back face lies behind a front face: culling them must give the
  // same maps, bit for bit.
  const hs::HandProfile prof = hs::loadProfile("default");
  const hs::Topology topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
  const HandMesh hand = handMesh(prof, topo, 10, -20, 5);
  hs::RasterScratch scratch;
  for (const std::string& name : hs::cameraPresetNames()) {
    const hs::Camera cam = hs::presetCamera(name, 256, 256);
    hs::RasterMaps culled, all;
    hs::rasterize(culled, scratch, cam, hand.pos.data(), hand.nrm.data(), topo.vertex_count,
                  topo.indices.data(), topo.triangle_count, topo.part_ids.data(), true);
    hs::rasterize(all, scratch, cam, hand.pos.data(), hand.nrm.data(), topo.vertex_count,
                  topo.indices.data(), topo.triangle_count, topo.part_ids.data(), false);
    // Counts, not EXPECT_EQ on the vectors (which would print 65,536 values on failure).
    auto differing = [](const auto& x, const auto& y) {
      size_t n = 0;
      for (size_t i = 0; i < x.size(); ++i) n += !(x[i] == y[i]);
      return n;
    };
    EXPECT_EQ(differing(culled.depth, all.depth), 0u) << name;
    EXPECT_EQ(differing(culled.normal, all.normal), 0u) << name;
    EXPECT_EQ(differing(culled.part, all.part), 0u) << name;
  }
}

} // namespace
