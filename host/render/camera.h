// handsynth: pinhole cameras (intrinsics + camera_from_hand), presets, camera files, and the
// projection of keypoints.
//
// Camera space (OpenCV convention): x right, y down, z forward along the optical axis, mm.
// A point p_cam projects to pixel coordinates u = fx * x / z + cx, v = fy * y / z + cy, where
// (0, 0) is the top-left corner of the image and pixel (i, j) covers [i, i+1) x [j, j+1), so its
// centre is (i + 0.5, j + 0.5). Depth Z is z (distance along the optical axis), > 0 in front.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace hs {

struct Camera {
  std::string name;                          // preset name or the "name" field of a camera file
  double fx = 0, fy = 0;                     // focal lengths, pixels
  double cx = 0, cy = 0;                     // principal point, pixels
  int width = 0, height = 0;                 // image size, pixels
  std::array<double, 16> camera_from_hand{}; // row-major 4x4 rigid transform, mm

  // p_cam = camera_from_hand * (p_hand, 1).
  std::array<double, 3> toCamera(const double* p_hand) const;
  // The camera's centre in hand space: -R^T t for camera_from_hand = [R t].
  std::array<double, 3> centreInHand() const;
  // Pixel coordinates (u, v) of a camera-space point (z > 0).
  std::array<double, 2> project(const std::array<double, 3>& p_cam) const;
};

// The camera that sees a left hand (the right hand mirrored in hand-space x) as the mirror
// image of what `c` sees of the right hand: camera_from_hand' = Mc C Mh (Mh, Mc: x negated in
// hand and camera space; still a rotation) and cx' = width - cx, so that u' = width - u.
Camera mirroredCamera(const Camera& c);

// Preset names, in a fixed order: "back", "palm", "thumb", "little", "tips".
const std::vector<std::string>& cameraPresetNames();

// A preset framing the default hand at rest (and the default pose set's rotations) in an image
// of width x height pixels. Throws hs::Error for an unknown name (listing the presets).
Camera presetCamera(const std::string& name, int width, int height);

// `spec`: a preset name, "all" (every preset), a comma-separated list of presets, or a path to a
// JSON camera file: one object or a list of objects, each
//   {"name": str, "fx": f, "fy": f, "cx": f, "cy": f, "width": i, "height": i,
//    "camera_from_hand": [16 numbers, row-major]}
// where width/height may be omitted (then the given width/height are used). Throws hs::Error
// naming the file, the camera index and the field on bad input (missing field, non-finite
// number, non-positive size or focal length, a camera_from_hand that is not rigid to 1e-4).
std::vector<Camera> loadCameras(const std::string& spec, int width, int height);

// Parses "WxH" (e.g. "256x256"), 1..8192 each; throws hs::Error otherwise.
std::array<int, 2> parseImageSize(const std::string& text);

} // namespace hs
