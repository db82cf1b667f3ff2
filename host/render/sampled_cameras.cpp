#include "host/render/sampled_cameras.h"

#include "host/model/dofs.h"
#include "host/model/layout.h"
#include "host/render/keypoints.h"
#include "host/util/error.h"
#include "host/util/names.h"
#include "host/util/random.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

namespace hs {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxDraws = 64;
constexpr double kInFrameMargin = 0.08; // of min(W, H): keypoints are inside the skin
constexpr double kLookJitterMm = 10.0;
constexpr double kCentreJitter = 0.05; // principal point, of the image size

using V3 = std::array<double, 3>;

V3 sub(V3 a, V3 b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(V3 a, V3 b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
V3 cross(V3 a, V3 b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
V3 scale(V3 a, double s) {
  return {a[0] * s, a[1] * s, a[2] * s};
}
V3 normalized(V3 a) {
  const double n = std::sqrt(dot(a, a));
  return n > 0 ? scale(a, 1.0 / n) : a;
}

// Streams of one draw of view k: (draw, view, purpose).
uint64_t stream(int draw, size_t view, uint64_t purpose) {
  return (uint64_t(draw) << 32) | (uint64_t(view) << 8) | purpose;
}

std::string viewName(const std::string& setup, size_t v) {
  return setup + "_" + std::to_string(v);
}

} // namespace

std::vector<std::string> SampledCameras::viewNames() const {
  std::vector<std::string> names;
  for (size_t v = 0; v < options_.views; ++v) names.push_back(viewName(options_.setup, v));
  return names;
}

const std::vector<std::string>& SampledCameras::setupNames() {
  static const std::vector<std::string> names = {"sphere", "egocentric", "desk", "third-person"};
  return names;
}

SampledCameras::SampledCameras(CameraSampling options) : options_(std::move(options)) {
  const CameraSampling& o = options_;
  if (o.views < 1 || o.views > 256) throw Error("--views must be in [1, 256]");
  if (!(std::isfinite(o.fit) && o.fit >= 0 && o.fit <= 1))
    throw Error("--fit must be in [0, 1] (0: off)");
  if (!(o.min_pixels >= 0 && o.min_pixels <= double(std::max(o.width, o.height))))
    throw Error("--min-pixels must be in [0, max(W, H)] (" +
                std::to_string(std::max(o.width, o.height)) + ")");
  if (o.fit > 0 && o.fit * double(std::min(o.width, o.height)) < o.min_pixels)
    throw Error("--min-pixels " + std::to_string(int(o.min_pixels)) + " with --fit " +
                std::to_string(o.fit) + ": fitted views span only " +
                std::to_string(int(o.fit * double(std::min(o.width, o.height)))) + " pixels");
  // Azimuth from +z (toward the wrist and elbow) toward +x, elevation toward +y (the back).
  if (o.setup == "sphere")
    sector_ = {0, 360, -75, 75, 350, 600, 0.9, 1.3, 30};
  else if (o.setup == "egocentric") // head-mounted: behind the wrist, above the back, wide
    sector_ = {-30, 30, 35, 75, 300, 550, 0.6, 0.9, 20};
  else if (o.setup == "desk") // a webcam in front of the raised hand's palm
    sector_ = {-40, 40, -75, -30, 400, 800, 1.0, 1.4, 15};
  else if (o.setup == "third-person") // a camera across the room
    sector_ = {0, 360, -20, 45, 600, 1200, 1.2, 2.0, 10};
  else
    throw Error("--camera-setup: unknown setup '" + o.setup + "' (" + joinNames(setupNames()) +
                ")");
}

void SampledCameras::camerasFor(size_t index, const float* pose_file_units, const HsRig& rig,
                                std::vector<Camera>& out) const {
  const CameraSampling& o = options_;
  float dofs[kDofFloatsPerPose];
  poseToKernelUnits(dofs, pose_file_units);
  HsSkeleton sk;
  hs_skeleton(&rig, dofs, &sk);
  float kp[kJointFloatsPerPose];
  handKeypoints(kp, rig, sk);
  V3 lo = {1e30, 1e30, 1e30}, hi = {-1e30, -1e30, -1e30};
  for (int j = 0; j < HS_NUM_JOINTS; ++j)
    for (int c = 0; c < 3; ++c)
      lo[size_t(c)] = std::min(lo[size_t(c)], double(kp[j * 3 + c])),
      hi[size_t(c)] = std::max(hi[size_t(c)], double(kp[j * 3 + c]));
  const V3 centre = scale({lo[0] + hi[0], lo[1] + hi[1], lo[2] + hi[2]}, 0.5);
  // The forearm's axis (the hand frame's +z after the global motion) from the wrist: a camera
  // within kArmConeDeg of it would look along the arm, which hides the hand.
  const V3 wrist = {sk.origin.x, sk.origin.y, sk.origin.z};
  const V3 arm_axis = normalized({sk.axis_z.x, sk.axis_z.y, sk.axis_z.z});
  const double cone_cos = std::cos(kArmConeDeg * kPi / 180);
  // Image "up": from the wrist toward the middle finger's MCP.
  const V3 up = normalized(sub({kp[9 * 3], kp[9 * 3 + 1], kp[9 * 3 + 2]}, {kp[0], kp[1], kp[2]}));
  const double side = double(std::min(o.width, o.height));
  out.clear();
  for (size_t v = 0; v < o.views; ++v) {
    Camera cam, best; // best: the in-frame draw with the largest box so far (min_pixels)
    double best_px = -1;
    bool passed = false;
    for (int draw = 0; draw < kMaxDraws; ++draw) {
      auto u = [&](uint64_t purpose) { return uniform01(o.seed, index, stream(draw, v, purpose)); };
      const Sector& s = sector_;
      const double az = (s.az_lo + (s.az_hi - s.az_lo) * u(0)) * kPi / 180;
      const double el = (s.el_lo + (s.el_hi - s.el_lo) * u(1)) * kPi / 180;
      const double dist = s.dist_lo + (s.dist_hi - s.dist_lo) * u(2);
      const double roll = s.roll_deg * (2 * u(3) - 1) * kPi / 180;
      const V3 look = {centre[0] + kLookJitterMm * (2 * u(4) - 1),
                       centre[1] + kLookJitterMm * (2 * u(5) - 1),
                       centre[2] + kLookJitterMm * (2 * u(6) - 1)};
      const V3 dir = {std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)};
      const V3 pos = {look[0] + dist * dir[0], look[1] + dist * dir[1], look[2] + dist * dir[2]};
      const V3 to_cam = sub(pos, wrist);
      // Drawn again when behind the arm (the last draw is kept whatever it is).
      if (dot(to_cam, arm_axis) > cone_cos * std::sqrt(dot(to_cam, to_cam)) && draw + 1 < kMaxDraws)
        continue;
      const V3 z = normalized(sub(look, pos));
      V3 down = sub(scale(z, dot(up, z)), up); // -up, orthogonal to z
      if (dot(down, down) < 1e-8) down = sub(scale(z, z[1]), V3{0, 1, 0});
      down = normalized(down);
      const V3 right = cross(down, z);
      const double c = std::cos(roll), sn = std::sin(roll);
      const V3 x = normalized(
          {c * right[0] + sn * down[0], c * right[1] + sn * down[1], c * right[2] + sn * down[2]});
      const V3 y = cross(z, x);
      cam = Camera{};
      cam.name = viewName(o.setup, v);
      cam.width = o.width;
      cam.height = o.height;
      const V3 rows[3] = {x, y, z};
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) cam.camera_from_hand[size_t(r * 4 + k)] = rows[r][size_t(k)];
        cam.camera_from_hand[size_t(r * 4 + 3)] = -dot(rows[r], pos);
      }
      cam.camera_from_hand[15] = 1;
      // Keypoints in normalized image coordinates (x/z, y/z).
      double nx0 = 1e30, nx1 = -1e30, ny0 = 1e30, ny1 = -1e30;
      bool in_front = true;
      for (int j = 0; j < HS_NUM_JOINTS; ++j) {
        const double p[3] = {kp[j * 3], kp[j * 3 + 1], kp[j * 3 + 2]};
        const auto q = cam.toCamera(p);
        if (q[2] < 50) in_front = false;
        nx0 = std::min(nx0, q[0] / q[2]), nx1 = std::max(nx1, q[0] / q[2]);
        ny0 = std::min(ny0, q[1] / q[2]), ny1 = std::max(ny1, q[1] / q[2]);
      }
      if (o.fit > 0) {
        // The keypoints' box spans `fit` of min(W, H), centred.
        const double extent = std::max(nx1 - nx0, ny1 - ny0);
        cam.fx = cam.fy = o.fit * side / std::max(extent, 1e-9);
        cam.cx = 0.5 * o.width - cam.fx * 0.5 * (nx0 + nx1);
        cam.cy = 0.5 * o.height - cam.fy * 0.5 * (ny0 + ny1);
        passed = true;
        break;
      }
      cam.fx = cam.fy = side * (s.focal_lo + (s.focal_hi - s.focal_lo) * u(7));
      cam.cx = o.width * (0.5 + kCentreJitter * (2 * u(8) - 1));
      cam.cy = o.height * (0.5 + kCentreJitter * (2 * u(9) - 1));
      const double m = kInFrameMargin * side;
      const bool inside = in_front && cam.fx * nx0 + cam.cx >= m &&
                          cam.fx * nx1 + cam.cx <= o.width - m && cam.fy * ny0 + cam.cy >= m &&
                          cam.fy * ny1 + cam.cy <= o.height - m;
      const double px = std::max(cam.fx * (nx1 - nx0), cam.fy * (ny1 - ny0));
      if (inside && px >= o.min_pixels) {
        passed = true;
        break;
      }
      if (inside && px > best_px) best = cam, best_px = px;
    }
    // No draw passed: the in-frame one with the largest hand, else the last.
    out.push_back(!passed && best_px >= 0 ? best : cam);
  }
}

std::unique_ptr<CameraProvider> makeCameraProvider(const ViewOptions& v) {
  if (v.views > 0)
    return std::make_unique<SampledCameras>(
        CameraSampling{v.setup, v.views, v.camera_seed, v.width, v.height, v.fit, v.min_pixels});
  return std::make_unique<FixedCameras>(loadCameras(v.cameras, v.width, v.height));
}

} // namespace hs
