#include "host/render/preview.h"

#include "host/model/topology.h"
#include "host/render/background.h"
#include "host/util/error.h"
#include "host/util/file_util.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <new>

namespace hs {

namespace {

using Rgb = std::array<unsigned char, 3>;

constexpr Rgb kBackground = {40, 40, 40}; // dark grey: distinct from every ramp colour
constexpr Rgb kGutter = {0, 0, 0};        // contact sheet gutters and empty cells
constexpr Rgb kInvalid = {0, 0, 0};       // a sensor's invalid pixels on the hand
constexpr int kGutterPx = 2;
constexpr float kAmbient = 0.15f;
constexpr float kTint = 0.5f; // how much of the normal-as-colour mixes into the shading

// Reversed viridis in four linear segments: near is bright yellow, far dark purple.
constexpr std::array<std::array<float, 3>, 5> kRamp = {{
    {253, 231, 37},
    {94, 201, 98},
    {33, 145, 140},
    {59, 82, 139},
    {68, 1, 84},
}};

unsigned char toByte(float v) {
  return static_cast<unsigned char>(std::lround(std::clamp(v, 0.0f, 255.0f)));
}

void put(std::vector<unsigned char>& pixels, size_t index, const Rgb& c) {
  std::memcpy(pixels.data() + 3 * index, c.data(), 3);
}

// t in [0, 1], 0 nearest.
Rgb rampColour(float t) {
  const float x = std::clamp(t, 0.0f, 1.0f) * float(kRamp.size() - 1);
  const size_t k = std::min(size_t(x), kRamp.size() - 2);
  const float f = x - float(k);
  Rgb c;
  for (int i = 0; i < 3; ++i) c[i] = toByte(kRamp[k][i] + f * (kRamp[k + 1][i] - kRamp[k][i]));
  return c;
}

// Lambert with the light at the camera (toward -z in camera space), tinted by (n + 1) / 2.
Rgb shadeNormal(const float* n) {
  const float lambert = std::max(0.0f, -n[2]);
  const float shade = kAmbient + (1.0f - kAmbient) * lambert;
  Rgb c;
  for (int i = 0; i < 3; ++i) {
    const float as_colour = 0.5f * (n[i] + 1.0f);
    c[i] = toByte(255.0f * shade * ((1.0f - kTint) + kTint * as_colour));
  }
  return c;
}

constexpr Rgb kBone = {255, 255, 255};
constexpr Rgb kVisible = {255, 48, 48};
constexpr Rgb kOccluded = {64, 224, 255};

// MediaPipe's 21 keypoints: 0 wrist, then thumb 1-4, index 5-8, middle 9-12, ring 13-16,
// little 17-20, each from its base to its tip.
constexpr std::array<std::array<int, 2>, 23> kBones = {{
    {0, 1},  {1, 2},   {2, 3},   {3, 4},   {0, 5},  {5, 6},   {6, 7},   {7, 8},
    {0, 9},  {9, 10},  {10, 11}, {11, 12}, {0, 13}, {13, 14}, {14, 15}, {15, 16},
    {0, 17}, {17, 18}, {18, 19}, {19, 20}, {5, 9},  {9, 13},  {13, 17},
}};

// One half of a preview: a w x h window at column x0 of the image.
struct Panel {
  Rgb8Image& image;
  int x0, w, h;
  void set(int x, int y, const Rgb& c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    put(image.pixels, size_t(y) * size_t(image.width) + size_t(x0 + x), c);
  }
};

// The segment a-b (pixel coordinates: pixel (i, j) covers [i, i+1) x [j, j+1)) clipped to the
// panel (Liang-Barsky), then one pixel per step along its longer axis.
void drawLine(Panel& p, std::array<double, 2> a, std::array<double, 2> b, const Rgb& c) {
  double t0 = 0, t1 = 1;
  const double d[2] = {b[0] - a[0], b[1] - a[1]};
  const double lo[2] = {0, 0}, hi[2] = {double(p.w), double(p.h)};
  for (int k = 0; k < 2; ++k) {
    if (d[k] == 0) {
      if (a[k] < lo[k] || a[k] >= hi[k]) return;
      continue;
    }
    double ta = (lo[k] - a[k]) / d[k], tb = (hi[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return;
  }
  const std::array<double, 2> s = {a[0] + t0 * d[0], a[1] + t0 * d[1]};
  const double len = (t1 - t0) * std::max(std::fabs(d[0]), std::fabs(d[1]));
  const int steps = int(std::ceil(len));
  for (int i = 0; i <= steps; ++i) {
    const double t = steps ? (t1 - t0) * double(i) / double(steps) : 0.0;
    p.set(int(std::floor(s[0] + t * d[0])), int(std::floor(s[1] + t * d[1])), c);
  }
}

// Pixels whose centres lie within kKeypointDotPx of (u, v); a ring keeps only the outer pixel.
void drawDot(Panel& p, std::array<double, 2> at, bool filled, const Rgb& c) {
  const int r = kKeypointDotPx;
  const int cx = int(std::floor(at[0])), cy = int(std::floor(at[1]));
  for (int y = cy - r - 1; y <= cy + r + 1; ++y)
    for (int x = cx - r - 1; x <= cx + r + 1; ++x) {
      const double dist = std::hypot(double(x) + 0.5 - at[0], double(y) + 0.5 - at[1]);
      if (dist <= double(r) && (filled || dist > double(r) - 1.0)) p.set(x, y, c);
    }
}

} // namespace

void drawKeypoints(Rgb8Image& preview, const ViewKeypoints& k) {
  const int w = preview.width / 2;
  for (int half = 0; half < 2; ++half) {
    Panel panel{preview, half * w, w, preview.height};
    for (const auto& [a, b] : kBones)
      if (k.in_front[size_t(a)] && k.in_front[size_t(b)])
        drawLine(panel, k.pixel[size_t(a)], k.pixel[size_t(b)], kBone);
    for (size_t j = 0; j < k.pixel.size(); ++j)
      if (k.in_front[j])
        drawDot(panel, k.pixel[j], k.visible[j], k.visible[j] ? kVisible : kOccluded);
  }
}

Rgb8Image previewImage(const RasterMaps& maps, const std::vector<float>* sensor) {
  const int w = maps.width, h = maps.height;
  assert(maps.depth.size() == size_t(w) * size_t(h) && maps.normal.size() == 3 * maps.depth.size());
  Rgb8Image image;
  image.width = 2 * w;
  image.height = h;
  image.pixels.resize(size_t(image.width) * size_t(h) * 3);

  // The ramp spans the hand's own depth range, so any hand distance uses all colours, widened
  // to the forearm's pixels within kForearmReachMm of it (the profile's forearm always is); the
  // rest of a long arm (host/render/arm.h, 4 m out of the frame) and a background surface
  // (host/render/background.h) take the colours at the ramp's ends.
  constexpr float kForearmReachMm = 250;
  float near = std::numeric_limits<float>::infinity(), far = -near;
  const uint32_t background_part = backgroundPartId(), forearm_part = forearmPartId();
  for (size_t p = 0; p < maps.depth.size(); ++p)
    if (std::isfinite(maps.depth[p]) && maps.part[p] != background_part &&
        maps.part[p] != forearm_part) {
      near = std::min(near, maps.depth[p]);
      far = std::max(far, maps.depth[p]);
    }
  const float hand_near = near, hand_far = far;
  for (size_t p = 0; p < maps.depth.size(); ++p)
    if (maps.part[p] == forearm_part) {
      const float d = maps.depth[p];
      if (!(hand_near <= hand_far)) { // no hand pixel: the forearm's own range
        near = std::min(near, d), far = std::max(far, d);
        continue;
      }
      if (d >= hand_near - kForearmReachMm) near = std::min(near, d);
      if (d <= hand_far + kForearmReachMm) far = std::max(far, d);
    }
  const float range = far > near ? far - near : 1.0f;

  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t src = size_t(y) * size_t(w) + size_t(x);
      const size_t left = size_t(y) * size_t(image.width) + size_t(x);
      const float d = maps.depth[src];
      if (!std::isfinite(d)) {
        put(image.pixels, left, kBackground);
        put(image.pixels, left + size_t(w), kBackground);
        continue;
      }
      put(image.pixels, left, shadeNormal(&maps.normal[3 * src]));
      if (sensor) {
        const float s = (*sensor)[src];
        if (s > 0)
          put(image.pixels, left + size_t(w),
              rampColour(std::min(1.0f, std::max(0.0f, (s - near) / range))));
        else
          put(image.pixels, left + size_t(w), kInvalid);
        continue;
      }
      put(image.pixels, left + size_t(w),
          rampColour(std::min(1.0f, std::max(0.0f, (d - near) / range))));
    }
  return image;
}

// Image k sits at x = (k % columns) * (width + 2), y = (k / columns) * (height + 2); the sheet
// is min(columns, count) images wide, with gutters only between images.
Rgb8Image contactSheet(const std::vector<Rgb8Image>& images, int columns) {
  if (columns < 1)
    throw Error("contact sheet: columns must be at least 1 (got " + std::to_string(columns) + ")");
  Rgb8Image sheet;
  if (images.empty()) return sheet;
  const int w = images[0].width, h = images[0].height;
  const int count = int(images.size());
  const int cols = std::min(columns, count), rows = (count + cols - 1) / cols;
  sheet.width = cols * w + (cols - 1) * kGutterPx;
  sheet.height = rows * h + (rows - 1) * kGutterPx;
  sheet.pixels.resize(size_t(sheet.width) * size_t(sheet.height) * 3);
  for (size_t i = 0; i < sheet.pixels.size(); i += 3)
    std::memcpy(sheet.pixels.data() + i, kGutter.data(), 3);
  const size_t row_bytes = size_t(w) * 3;
  for (int k = 0; k < count; ++k) {
    const Rgb8Image& img = images[size_t(k)];
    assert(img.width == w && img.height == h && img.pixels.size() == row_bytes * size_t(h));
    const int x0 = (k % cols) * (w + kGutterPx), y0 = (k / cols) * (h + kGutterPx);
    for (int y = 0; y < h; ++y)
      std::memcpy(sheet.pixels.data() + (size_t(y0 + y) * size_t(sheet.width) + size_t(x0)) * 3,
                  img.pixels.data() + size_t(y) * row_bytes, row_bytes);
  }
  return sheet;
}

} // namespace hs
