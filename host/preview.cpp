#include "host/preview.h"

#include "host/error.h"
#include "host/file_util.h"

#include <png.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <limits>
#include <new>

namespace hs {

namespace {

using Rgb = std::array<unsigned char, 3>;

constexpr Rgb kBackground = {40, 40, 40}; // dark grey: distinct from every ramp colour
constexpr Rgb kGutter = {0, 0, 0};        // contact sheet gutters and empty cells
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

// libpng reports errors through these; only trivially destructible state lives across setjmp.
struct PngError {
  char message[256] = "";
};

void onPngError(png_structp png, png_const_charp msg) {
  auto* err = static_cast<PngError*>(png_get_error_ptr(png));
  std::snprintf(err->message, sizeof err->message, "%s", msg);
  png_longjmp(png, 1);
}

void onPngWarning(png_structp, png_const_charp) {}

void pngWrite(png_structp png, png_bytep data, png_size_t size) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  bool ok = true;
  try {
    out->append(reinterpret_cast<const char*>(data), size);
  } catch (...) {
    ok = false;
  }
  if (!ok) png_error(png, "out of memory"); // outside the try: no C++ frame to unwind
}

void pngFlush(png_structp) {}

// Returns false with err.message set on failure.
bool encodePng(const Rgb8Image& image, std::string& out, PngError& err) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, onPngError, onPngWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    std::snprintf(err.message, sizeof err.message, "out of memory");
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, &out, pngWrite, pngFlush);
  png_set_IHDR(png, info, png_uint_32(image.width), png_uint_32(image.height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y)
    png_write_row(png, image.pixels.data() + size_t(y) * size_t(image.width) * 3);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

struct PngSource {
  const std::string* data;
  size_t pos;
};

void pngRead(png_structp png, png_bytep dst, png_size_t size) {
  auto* src = static_cast<PngSource*>(png_get_io_ptr(png));
  if (src->data->size() - src->pos < size) png_error(png, "truncated file");
  std::memcpy(dst, src->data->data() + src->pos, size);
  src->pos += size;
}

// Decodes any PNG into RGB8 (palette, grey and 16-bit expanded or stripped, alpha dropped).
// `image` belongs to the caller's frame, so a longjmp here skips no destructor.
bool decodePng(const std::string& data, Rgb8Image& image, PngError& err) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, onPngError, onPngWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    std::snprintf(err.message, sizeof err.message, "out of memory");
    return false;
  }
  PngSource src{&data, 0};
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, &src, pngRead);
  png_read_info(png, info);
  png_set_expand(png);
  png_set_strip_16(png);
  png_set_strip_alpha(png);
  png_set_gray_to_rgb(png);
  const int passes = png_set_interlace_handling(png); // 7 for interlaced files, else 1
  png_read_update_info(png, info);
  if (png_get_channels(png, info) != 3 || png_get_bit_depth(png, info) != 8)
    png_error(png, "unsupported pixel format");
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  if (w > png_uint_32(std::numeric_limits<int>::max()) ||
      h > png_uint_32(std::numeric_limits<int>::max()))
    png_error(png, "image too large");
  image.width = int(w);
  image.height = int(h);
  bool allocated = true;
  try {
    image.pixels.resize(size_t(w) * size_t(h) * 3);
  } catch (const std::bad_alloc&) {
    allocated = false;
  }
  if (!allocated) png_error(png, "out of memory");
  // Row by row (each pass for interlaced files): no row-pointer vector for a longjmp to skip.
  for (int pass = 0; pass < passes; ++pass)
    for (png_uint_32 y = 0; y < h; ++y)
      png_read_row(png, image.pixels.data() + size_t(y) * w * 3, nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

} // namespace

Rgb8Image previewImage(const RasterMaps& maps) {
  const int w = maps.width, h = maps.height;
  assert(maps.depth.size() == size_t(w) * size_t(h) && maps.normal.size() == 3 * maps.depth.size());
  Rgb8Image image;
  image.width = 2 * w;
  image.height = h;
  image.pixels.resize(size_t(image.width) * size_t(h) * 3);

  // The ramp spans the foreground's own depth range, so any hand distance uses all colours.
  float near = std::numeric_limits<float>::infinity(), far = -near;
  for (float d : maps.depth)
    if (std::isfinite(d)) {
      near = std::min(near, d);
      far = std::max(far, d);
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
      put(image.pixels, left + size_t(w), rampColour((d - near) / range));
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

void writePng(const std::string& path, const Rgb8Image& image) {
  assert(image.pixels.size() == size_t(image.width) * size_t(image.height) * 3);
  // Encode in memory, then one atomic write: no partial PNG is ever visible at `path`.
  std::string data;
  PngError err;
  if (!encodePng(image, data, err)) throw Error(path + ": cannot write PNG: " + err.message);
  writeFileAtomic(path, data);
}

Rgb8Image readPng(const std::string& path) {
  const std::string data = readFile(path);
  if (data.size() < 8 || png_sig_cmp(reinterpret_cast<png_const_bytep>(data.data()), 0, 8) != 0)
    throw Error(path + ": not a PNG file");
  Rgb8Image image;
  PngError err;
  if (!decodePng(data, image, err)) throw Error(path + ": bad PNG: " + err.message);
  return image;
}

} // namespace hs
