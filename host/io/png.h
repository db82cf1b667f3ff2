// handsynth: PNG files: 8-bit RGB for the previews, 16-bit grey for depth in millimetres.
#pragma once

#include "host/render/preview.h"

#include <cstdint>
#include <string>
#include <vector>

namespace hs {

// Write a PNG with libpng, atomically (temporary + rename); hs::Error naming the file on failure.
void writePng(const std::string& path, const Rgb8Image& image);

// Read back (for tests): throws hs::Error on a bad file.
Rgb8Image readPng(const std::string& path);

struct Gray16Image {
  int width = 0, height = 0;
  std::vector<uint16_t> pixels; // row-major, width * height
};
// 16-bit greyscale PNG, atomically; readPng16 reads only 16-bit greyscale files.
void writePng16(const std::string& path, const Gray16Image& image);
Gray16Image readPng16(const std::string& path);

} // namespace hs
