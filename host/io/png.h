// handsynth: PNG files (8-bit RGB) for the previews.
#pragma once

#include "host/render/preview.h"

#include <string>

namespace hs {

// Write a PNG with libpng, atomically (temporary + rename); hs::Error naming the file on failure.
void writePng(const std::string& path, const Rgb8Image& image);

// Read back (for tests): throws hs::Error on a bad file.
Rgb8Image readPng(const std::string& path);

} // namespace hs
