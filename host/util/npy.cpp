// The .npy format (NumPy format 1.0/2.0, little-endian, C order): header text, whole-array
// writing and reading. Used by pose reading (host/poses) and by the batched mesh output.
#include "host/util/npy.h"

#include "host/util/checked.h"
#include "host/util/error.h"
#include "host/util/file_util.h"

#include <algorithm>
#include <charconv>
#include <limits>
#include <string_view>
#include <system_error>

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "npy.cpp assumes a little-endian host"
#endif

namespace hs {
namespace {

constexpr std::string_view kNpyMagic{"\x93NUMPY", 6};

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw Error(path + ": " + what);
}

// Minimal reader for the Python-literal dict in an NPY header.
class NpyDictParser {
public:
  NpyDictParser(const std::string& path, std::string_view text) : path_(path), text_(text) {}

  void skipSpace() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t' ||
                                   text_[pos_] == '\n' || text_[pos_] == '\r'))
      ++pos_;
  }
  bool consume(char c) {
    skipSpace();
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!consume(c)) fail(std::string("expected '") + c + "'");
  }
  std::string parseString() {
    skipSpace();
    if (pos_ >= text_.size() || (text_[pos_] != '\'' && text_[pos_] != '"'))
      fail("expected a quoted string");
    char quote = text_[pos_++];
    size_t end = text_.find(quote, pos_);
    if (end == std::string_view::npos) fail("unterminated string");
    std::string value(text_.substr(pos_, end - pos_));
    pos_ = end + 1;
    return value;
  }
  bool parseBool() {
    skipSpace();
    if (text_.substr(pos_, 4) == "True") {
      pos_ += 4;
      return true;
    }
    if (text_.substr(pos_, 5) == "False") {
      pos_ += 5;
      return false;
    }
    fail("expected True or False");
  }
  std::vector<size_t> parseShape() {
    expect('(');
    std::vector<size_t> shape;
    while (!consume(')')) {
      skipSpace();
      size_t begin = pos_;
      while (pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9') ++pos_;
      size_t value = 0;
      if (!parseSize(text_.substr(begin, pos_ - begin), value)) fail("bad shape");
      if (pos_ < text_.size() && text_[pos_] == 'L') ++pos_; // Python 2 longs
      shape.push_back(value);
      if (!consume(',')) {
        expect(')');
        break;
      }
    }
    return shape;
  }
  bool atEnd() {
    skipSpace();
    return pos_ == text_.size();
  }
  [[noreturn]] void fail(const std::string& what) const {
    hs::fail(path_, "bad .npy header: " + what);
  }

private:
  const std::string& path_;
  std::string_view text_;
  size_t pos_ = 0;
};

const char* npyDescr(NpyType type) {
  switch (type) {
  case NpyType::kFloat32:
    return "<f4";
  case NpyType::kFloat64:
    return "<f8";
  case NpyType::kInt32:
    return "<i4";
  }
  return "<f4";
}

} // namespace

size_t npyItemSize(NpyType type) {
  return type == NpyType::kFloat64 ? 8 : 4;
}

std::string npyHeader(NpyType type, const std::vector<size_t>& shape, size_t min_total) {
  std::string dict = "{'descr': '";
  dict += npyDescr(type);
  dict += "', 'fortran_order': False, 'shape': (";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) dict += ' ';
    dict += std::to_string(shape[i]);
    dict += ',';
  }
  // Python writes (a,) for rank 1 but (a, b) without the trailing comma otherwise.
  if (shape.size() > 1) dict.pop_back();
  dict += "), }";
  // Version 1.0 has a u16 length; numpy falls back to 2.0 (u32) for longer headers.
  size_t prefix = kNpyMagic.size() + 2 + 2;
  bool v2 = prefix + dict.size() + 1 > 0xffff;
  if (v2) prefix += 2;
  size_t total = (std::max(prefix + dict.size() + 1, min_total) + 63) / 64 * 64;
  dict.append(total - prefix - dict.size() - 1, ' ');
  dict += '\n';
  size_t length = dict.size();
  std::string header(kNpyMagic);
  header += static_cast<char>(v2 ? 2 : 1);
  header += static_cast<char>(0);
  for (int b = 0; b < (v2 ? 4 : 2); ++b) header += static_cast<char>((length >> (8 * b)) & 0xff);
  return header + dict;
}

void writeNpy(const std::string& path, NpyType type, const std::vector<size_t>& shape,
              const void* data) {
  size_t bytes = npyItemSize(type);
  for (size_t extent : shape)
    if (!mulSize(bytes, extent, bytes)) fail(path, "npy array too large");
  AtomicFile file(path);
  file.write(npyHeader(type, shape));
  if (bytes > 0) file.write(data, bytes);
  file.commit();
}

NpyHeader parseNpyHeader(const std::string& path, const char* bytes, size_t size,
                         bool accept_int32) {
  if (size < 8 || std::string_view(bytes, 6) != kNpyMagic)
    fail(path, "not an .npy file (bad magic)");
  auto byte = [&](size_t i) { return static_cast<unsigned char>(bytes[i]); };
  unsigned major = byte(6), minor = byte(7);
  if ((major != 1 && major != 2) || minor != 0)
    fail(path, ".npy format version " + std::to_string(major) + "." + std::to_string(minor) +
                   " not supported (expected 1.0 or 2.0)");
  // Version 1.0 has a u16 header length, 2.0 a u32.
  const size_t prefix = major == 1 ? 10 : 12;
  if (size < prefix) fail(path, "bad .npy header: truncated");
  size_t length = 0;
  for (size_t i = prefix; i-- > 8;) length = (length << 8) | byte(i);
  if (length > size - prefix) fail(path, "bad .npy header: truncated");

  NpyDictParser parser(path, std::string_view(bytes + prefix, length));
  std::string descr;
  bool have_descr = false, have_order = false, have_shape = false, fortran_order = false;
  NpyHeader header;
  parser.expect('{');
  while (!parser.consume('}')) {
    std::string key = parser.parseString();
    parser.expect(':');
    if (key == "descr" && !have_descr) {
      descr = parser.parseString();
      have_descr = true;
    } else if (key == "fortran_order" && !have_order) {
      fortran_order = parser.parseBool();
      have_order = true;
    } else if (key == "shape" && !have_shape) {
      header.shape = parser.parseShape();
      have_shape = true;
    } else {
      parser.fail("unexpected or repeated key '" + key + "'");
    }
    if (!parser.consume(',')) {
      parser.expect('}');
      break;
    }
  }
  if (!parser.atEnd()) parser.fail("trailing text after the dict");
  if (!have_descr || !have_order || !have_shape)
    parser.fail("needs the keys 'descr', 'fortran_order' and 'shape'");
  const char* expected = accept_int32 ? "expected '<f4', '<f8' or '<i4'"
                                      : "expected '<f4' or '<f8': little-endian float32 or float64";
  if (descr == "<f4") {
    header.type = NpyType::kFloat32;
  } else if (descr == "<f8") {
    header.type = NpyType::kFloat64;
  } else if (descr == "<i4" && accept_int32) {
    header.type = NpyType::kInt32;
  } else if (!descr.empty() && descr[0] == '>') {
    fail(path, "dtype '" + descr + "' not supported (big-endian; " + expected + ")");
  } else {
    fail(path, "dtype '" + descr + "' not supported (" + expected + ")");
  }
  if (fortran_order)
    fail(path, "fortran_order True not supported (expected C order; use "
               "numpy.ascontiguousarray)");

  header.data_offset = prefix + length;
  header.data_size = npyItemSize(header.type);
  for (size_t extent : header.shape) {
    if (!mulSize(header.data_size, extent, header.data_size))
      fail(path, "shape " + npyShapeText(header.shape) + " is too large");
  }
  return header;
}

std::string npyShapeText(const std::vector<size_t>& shape) {
  std::string text = "(";
  for (size_t i = 0; i < shape.size(); ++i) text += (i ? ", " : "") + std::to_string(shape[i]);
  return text + (shape.size() == 1 ? ",)" : ")");
}

NpyArray readNpy(const std::string& path) {
  std::string contents = readFile(path);
  NpyHeader header = parseNpyHeader(path, contents.data(), contents.size());
  size_t available = contents.size() - header.data_offset;
  if (available < header.data_size)
    fail(path, "truncated npy data: " + std::to_string(available) + " bytes, expected " +
                   std::to_string(header.data_size));
  if (available > header.data_size)
    fail(path, "npy file has " + std::to_string(available - header.data_size) +
                   " bytes of trailing data");
  NpyArray array;
  array.type = header.type;
  array.shape = std::move(header.shape);
  const unsigned char* data =
      reinterpret_cast<const unsigned char*>(contents.data()) + header.data_offset;
  array.data.assign(data, data + header.data_size);
  return array;
}

} // namespace hs
