// PNG coding with libpng (8-bit RGB, 16-bit grey), through memory so the file goes through
// AtomicFile.
#include "host/io/png.h"

#include "host/util/error.h"
#include "host/util/file_util.h"

#include <png.h>

#include <cassert>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <string>

namespace hs {

namespace {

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

// Returns false with err.message set on failure. rows: height rows of row_bytes each.
bool encodeRows(int width, int height, int bit_depth, int colour, const unsigned char* rows,
                size_t row_bytes, std::string& out, PngError& err) {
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
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), bit_depth, colour,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (bit_depth == 16) png_set_swap(png); // our samples are little-endian, PNG's big-endian
  for (int y = 0; y < height; ++y)
    png_write_row(png, const_cast<png_bytep>(rows + size_t(y) * row_bytes));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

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

// Decodes a 16-bit greyscale PNG (anything else is an error).
bool decodeGray16(const std::string& data, Gray16Image& image, PngError& err) {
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
  if (png_get_color_type(png, info) != PNG_COLOR_TYPE_GRAY || png_get_bit_depth(png, info) != 16 ||
      png_get_interlace_type(png, info) != PNG_INTERLACE_NONE)
    png_error(png, "not a 16-bit greyscale PNG");
  png_set_swap(png);
  png_read_update_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  if (w > 65536 || h > 65536) png_error(png, "image too large");
  image.width = int(w);
  image.height = int(h);
  bool allocated = true;
  try {
    image.pixels.resize(size_t(w) * size_t(h));
  } catch (const std::bad_alloc&) {
    allocated = false;
  }
  if (!allocated) png_error(png, "out of memory");
  for (png_uint_32 y = 0; y < h; ++y)
    png_read_row(png, reinterpret_cast<png_bytep>(image.pixels.data() + size_t(y) * w), nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

} // namespace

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

void writePng16(const std::string& path, const Gray16Image& image) {
  assert(image.pixels.size() == size_t(image.width) * size_t(image.height));
  std::string data;
  PngError err;
  if (!encodeRows(image.width, image.height, 16, PNG_COLOR_TYPE_GRAY,
                  reinterpret_cast<const unsigned char*>(image.pixels.data()),
                  size_t(image.width) * 2, data, err))
    throw Error(path + ": cannot write PNG: " + err.message);
  writeFileAtomic(path, data);
}

Gray16Image readPng16(const std::string& path) {
  const std::string data = readFile(path);
  Gray16Image image;
  PngError err;
  if (!decodeGray16(data, image, err)) throw Error(path + ": cannot read PNG: " + err.message);
  return image;
}

} // namespace hs
