// handsynth: previews for people: shaded normals next to coloured depth, and a contact sheet
// (composition only; PNG coding is host/io/png.h).
#pragma once

#include "host/render/keypoints.h"
#include "host/render/raster.h"

#include <string>
#include <vector>

namespace hs {

// RGB8 image, row-major, 3 bytes per pixel.
struct Rgb8Image {
  int width = 0, height = 0;
  std::vector<unsigned char> pixels;
};

// Side by side: left the normal map shaded (Lambert with a fixed light from the camera, plus the
// normal as colour), right the depth as a colour ramp normalized to the hand's own min/max
// depth (a background surface clamped to the ramp's ends); background dark grey. Output width 2 * maps.width, height maps.height. With a sensor's
// depth (mm, 0 = invalid; host/sensor/sensor.h), the right half shows it instead, on the clean
// depth's ramp, its invalid pixels on the hand black.
Rgb8Image previewImage(const RasterMaps& maps, const std::vector<float>* sensor_depth = nullptr);

// The view's 2-D keypoints (MediaPipe order, as projectKeypoints returns them) drawn over a
// previewImage, the same on both halves (each preview.width / 2 wide): the skeleton's bones
// (wrist to each finger's base, along each finger, across the knuckles) as white 1-pixel lines,
// then each keypoint as a disc of radius kKeypointDotPx: filled red when visible, a hollow
// cyan ring when occluded. Keypoints behind the camera, and bones with such an end, are not
// drawn; whatever falls outside a half is clipped to it.
constexpr int kKeypointDotPx = 3;
void drawKeypoints(Rgb8Image& preview, const ViewKeypoints& keypoints);

// Contact sheet: images (all the same size) in a grid `columns` wide: image k at
// x = (k % cols) (w + 2), y = (k / cols) (h + 2) with cols = min(columns, count); 2-pixel black
// gutters between images, empty cells black. columns < 1 throws hs::Error.
Rgb8Image contactSheet(const std::vector<Rgb8Image>& images, int columns);

} // namespace hs
