// handsynth: previews for people: shaded normals next to coloured depth, and a contact sheet
// (composition only; PNG coding is host/io/png.h).
#pragma once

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
// normal as colour), right the depth as a colour ramp normalized to the foreground's own min/max
// depth; background dark grey. Output width 2 * maps.width, height maps.height.
Rgb8Image previewImage(const RasterMaps& maps);

// Contact sheet: images (all the same size) in a grid `columns` wide: image k at
// x = (k % cols) (w + 2), y = (k / cols) (h + 2) with cols = min(columns, count); 2-pixel black
// gutters between images, empty cells black. columns < 1 throws hs::Error.
Rgb8Image contactSheet(const std::vector<Rgb8Image>& images, int columns);

} // namespace hs
