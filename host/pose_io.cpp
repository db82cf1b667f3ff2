#include "host/pose_io.h"

#include "host/error.h"
#include "host/file_util.h"

#include <algorithm>
#include <array>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <system_error>

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "pose_io.cpp reads little-endian .npy data by memcpy; port it for this host"
#endif

namespace hs {

namespace {

constexpr std::string_view kIdColumn = "id";

bool isBlankChar(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && isBlankChar(s.front())) s.remove_prefix(1);
  while (!s.empty() && isBlankChar(s.back())) s.remove_suffix(1);
  return s;
}

bool endsWithIgnoreCase(const std::string& s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (size_t i = 0; i < suffix.size(); ++i) {
    char c = s[s.size() - suffix.size() + i];
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    if (c != suffix[i]) return false;
  }
  return true;
}

// Shortest text that reads back as the same float, for messages.
std::string floatText(float v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

// Parse a whole field as a float in file units; on failure returns what is wrong with it.
const char* parseNumber(std::string_view field, float& out) {
  if (field.empty()) return "empty field";
  if (field.find('"') != std::string_view::npos) return "quoted fields are not supported";
  std::string_view digits = field;
  // from_chars rejects a leading '+', which strtod (and most CSV writers' users) accept.
  if (digits.size() > 1 && digits[0] == '+' && digits[1] != '-' && digits[1] != '+')
    digits.remove_prefix(1);
  double v = 0;
  auto res = std::from_chars(digits.data(), digits.data() + digits.size(), v);
  if (res.ec == std::errc::result_out_of_range) return "number out of range";
  if (res.ec != std::errc() || res.ptr != digits.data() + digits.size()) return "not a number";
  if (!std::isfinite(v)) return "not finite";
  if (std::fabs(v) > double(FLT_MAX)) return "number out of range";
  out = float(v);
  return nullptr;
}

// Splits one CSV line at commas, into a reused vector (no per-field allocation).
void splitFields(std::string_view line, std::vector<std::string_view>& fields) {
  fields.clear();
  if (trim(line).empty()) return; // a blank line has no fields at all
  size_t start = 0;
  for (;;) {
    size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      fields.push_back(trim(line.substr(start)));
      return;
    }
    fields.push_back(trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

// CSV fields are plain: no quoting, so no commas or newlines inside a field (ids included).
PoseBatch readCsv(const std::string& path, const std::string& text, const HandProfile& profile) {
  std::string_view rest(text);
  if (rest.substr(0, 3) == "\xEF\xBB\xBF") rest.remove_prefix(3); // UTF-8 BOM from spreadsheets
  if (rest.find_first_not_of(" \t\r\n\f\v") == std::string_view::npos)
    throw Error(path +
                ": empty file (expected a header line of DOF names, then one pose per line)");

  auto nextLine = [&rest]() {
    size_t nl = rest.find('\n');
    std::string_view line = rest.substr(0, nl);
    rest = nl == std::string_view::npos ? std::string_view() : rest.substr(nl + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  };

  // Header: column k -> DOF index, or -1 for the id column.
  std::vector<std::string_view> fields;
  std::string_view header = nextLine();
  splitFields(header, fields);
  if (fields.empty())
    throw Error(path + ": header (line 1) is blank (expected DOF names separated by commas)");
  const size_t num_fields = fields.size();
  std::vector<int> column_dof(num_fields);
  std::vector<std::string> column_name(num_fields);
  std::array<bool, kNumDofs> seen{};
  int id_column = -1;
  for (size_t k = 0; k < num_fields; ++k) {
    std::string_view name = fields[k];
    column_name[k] = std::string(name);
    std::string where =
        path + ": header, column " + std::to_string(k + 1) + " '" + column_name[k] + "': ";
    if (name == kIdColumn) {
      if (id_column >= 0) throw Error(where + "duplicate column");
      id_column = int(k);
      column_dof[k] = -1;
      continue;
    }
    int dof = findDof(name);
    if (dof < 0) throw Error(where + "unknown DOF (see 'handsynth dofs')");
    if (seen[dof]) throw Error(where + "duplicate column");
    seen[dof] = true;
    column_dof[k] = dof;
  }

  // Trailing blank lines are ignored; a blank line before the last data line is an error.
  while (!rest.empty()) {
    size_t last_nl = rest.find_last_of('\n', rest.size() - 1);
    std::string_view tail = last_nl == std::string_view::npos ? rest : rest.substr(last_nl + 1);
    if (!trim(tail).empty()) break;
    rest = last_nl == std::string_view::npos ? std::string_view() : rest.substr(0, last_nl);
  }
  if (rest.empty())
    throw Error(path + ": header only, no data rows (expected one pose per line after it)");

  PoseBatch batch;
  size_t estimated_rows = size_t(std::count(rest.begin(), rest.end(), '\n')) + 1;
  batch.values.reserve(estimated_rows * kNumDofs);
  batch.ids.reserve(estimated_rows);
  size_t row = 0, line_no = 1;
  while (!rest.empty()) {
    std::string_view line = nextLine();
    ++row;
    ++line_no;
    auto where = [&]() {
      return path + ": row " + std::to_string(row) + " (line " + std::to_string(line_no) + ")";
    };
    splitFields(line, fields);
    if (fields.size() != num_fields)
      throw Error(where() + ": expected " + std::to_string(num_fields) + " fields, found " +
                  std::to_string(fields.size()));
    size_t base = batch.values.size();
    batch.values.insert(batch.values.end(), profile.rest.begin(), profile.rest.end());
    float* pose = batch.values.data() + base;
    std::string id;
    for (size_t k = 0; k < num_fields; ++k) {
      const char* problem = nullptr;
      if (column_dof[k] < 0) {
        if (fields[k].find('"') != std::string_view::npos)
          problem = "quoted fields are not supported";
        else
          id = std::string(fields[k]);
      } else {
        problem = parseNumber(fields[k], pose[column_dof[k]]);
      }
      if (problem) {
        std::string what = problem;
        if (!fields[k].empty() && std::strcmp(problem, "empty field") != 0)
          what += " ('" + std::string(fields[k]) + "')";
        throw Error(where() + ", column '" + column_name[k] + "': " + what);
      }
    }
    batch.ids.push_back(std::move(id));
  }
  batch.count = row;
  return batch;
}

// A minimal reader for the Python-literal dict in an .npy header.
class NpyHeaderParser {
public:
  NpyHeaderParser(std::string_view text, const std::string& path) : s_(text), path_(path) {}

  void parse(std::string& descr, bool& fortran_order, std::vector<uint64_t>& shape) {
    bool have_descr = false, have_order = false, have_shape = false;
    expect('{');
    for (;;) {
      skipSpace();
      if (peek() == '}') break;
      std::string key = parseString();
      expect(':');
      if (key == "descr") {
        descr = parseString();
        have_descr = true;
      } else if (key == "fortran_order") {
        fortran_order = parseBool();
        have_order = true;
      } else if (key == "shape") {
        shape = parseTuple();
        have_shape = true;
      } else {
        fail("unexpected key '" + key + "'");
      }
      skipSpace();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      skipSpace();
      if (peek() != '}') fail("expected ',' or '}'");
    }
    if (!have_descr || !have_order || !have_shape)
      fail("needs the keys 'descr', 'fortran_order' and 'shape'");
  }

private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(path_ + ": bad .npy header: " + what);
  }
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void skipSpace() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n')) ++pos_;
  }
  void expect(char c) {
    skipSpace();
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string parseString() {
    skipSpace();
    char quote = peek();
    if (quote != '\'' && quote != '"') fail("expected a quoted string");
    size_t end = s_.find(quote, pos_ + 1);
    if (end == std::string_view::npos) fail("unterminated string");
    std::string out(s_.substr(pos_ + 1, end - pos_ - 1));
    pos_ = end + 1;
    return out;
  }
  bool parseBool() {
    skipSpace();
    if (s_.substr(pos_, 4) == "True") {
      pos_ += 4;
      return true;
    }
    if (s_.substr(pos_, 5) == "False") {
      pos_ += 5;
      return false;
    }
    fail("expected True or False");
  }
  std::vector<uint64_t> parseTuple() {
    expect('(');
    std::vector<uint64_t> dims;
    for (;;) {
      skipSpace();
      if (peek() == ')') break;
      uint64_t v = 0;
      auto res = std::from_chars(s_.data() + pos_, s_.data() + s_.size(), v);
      if (res.ec != std::errc()) fail("bad shape");
      pos_ = size_t(res.ptr - s_.data());
      if (peek() == 'L') ++pos_; // Python 2 longs
      dims.push_back(v);
      skipSpace();
      if (peek() == ',')
        ++pos_;
      else if (peek() != ')')
        fail("bad shape");
    }
    ++pos_;
    return dims;
  }

  std::string_view s_;
  const std::string& path_;
  size_t pos_ = 0;
};

uint32_t readLe(const std::string& data, size_t offset, int bytes) {
  uint32_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | uint8_t(data[offset + size_t(i)]);
  return v;
}

PoseBatch readNpy(const std::string& path, const std::string& data) {
  static constexpr char kMagic[] = "\x93NUMPY";
  constexpr size_t kMagicLen = sizeof kMagic - 1;
  if (data.size() < kMagicLen + 2 || data.compare(0, kMagicLen, kMagic) != 0)
    throw Error(path + ": not an .npy file (bad magic)");
  int major = uint8_t(data[kMagicLen]), minor = uint8_t(data[kMagicLen + 1]);
  if ((major != 1 && major != 2) || minor != 0)
    throw Error(path + ": .npy format version " + std::to_string(major) + "." +
                std::to_string(minor) + " not supported (expected 1.0 or 2.0)");
  size_t len_bytes = major == 1 ? 2 : 4;
  size_t header_start = kMagicLen + 2 + len_bytes;
  if (data.size() < header_start) throw Error(path + ": bad .npy header: truncated");
  size_t header_len = readLe(data, kMagicLen + 2, int(len_bytes));
  if (data.size() - header_start < header_len) throw Error(path + ": bad .npy header: truncated");

  std::string descr;
  bool fortran_order = false;
  std::vector<uint64_t> shape;
  NpyHeaderParser(std::string_view(data).substr(header_start, header_len), path)
      .parse(descr, fortran_order, shape);

  size_t item_size = 0;
  if (descr == "<f4")
    item_size = 4;
  else if (descr == "<f8")
    item_size = 8;
  else
    throw Error(path + ": dtype '" + descr +
                "' not supported (expected '<f4' or '<f8': little-endian float32 or float64)");
  if (fortran_order)
    throw Error(path + ": fortran_order True not supported (expected C order; use "
                       "numpy.ascontiguousarray)");
  auto shapeText = [&]() {
    std::string t = "(";
    for (size_t i = 0; i < shape.size(); ++i) t += (i ? ", " : "") + std::to_string(shape[i]);
    return t + (shape.size() == 1 ? ",)" : ")");
  };
  if (shape.size() != 2 || shape[1] != uint64_t(kNumDofs) || shape[0] == 0)
    throw Error(path + ": shape " + shapeText() + " not supported (expected (N, " +
                std::to_string(kNumDofs) + ") with N >= 1)");

  const uint64_t count = shape[0];
  const uint64_t row_bytes = uint64_t(kNumDofs) * item_size;
  const size_t actual = data.size() - header_start - header_len;
  if (count > SIZE_MAX / row_bytes) throw Error(path + ": shape " + shapeText() + " is too large");
  const size_t expected = size_t(count * row_bytes);
  if (actual != expected)
    throw Error(path + (actual < expected ? ": truncated data" : ": extra bytes after the data") +
                ": expected " + std::to_string(expected) + " data bytes, found " +
                std::to_string(actual));

  PoseBatch batch;
  batch.count = size_t(count);
  batch.values.resize(batch.count * kNumDofs);
  batch.ids.assign(batch.count, std::string());
  const char* src = data.data() + header_start + header_len;
  const auto& table = dofTable();
  for (size_t i = 0; i < batch.values.size(); ++i) {
    double v;
    if (item_size == 4) {
      float f;
      std::memcpy(&f, src + i * 4, 4);
      v = f;
    } else {
      std::memcpy(&v, src + i * 8, 8);
    }
    const char* problem = !std::isfinite(v)                ? "not finite"
                          : std::fabs(v) > double(FLT_MAX) ? "outside the float32 range"
                                                           : nullptr;
    if (problem) {
      size_t c = i % kNumDofs;
      throw Error(path + ": row " + std::to_string(i / kNumDofs + 1) + ", column " +
                  std::to_string(c + 1) + " '" + table[c].name + "': " + problem);
    }
    batch.values[i] = float(v);
  }
  return batch;
}

} // namespace

PoseBatch readPoses(const std::string& path, const HandProfile& profile) {
  bool csv = endsWithIgnoreCase(path, ".csv"), npy = endsWithIgnoreCase(path, ".npy");
  if (!csv && !npy) throw Error(path + ": unknown pose file type (expected a .csv or .npy file)");
  std::string data = readFile(path);
  return csv ? readCsv(path, data, profile) : readNpy(path, data);
}

size_t applyLimits(PoseBatch& batch, const HandProfile& profile, bool clamp,
                   const std::string& path) {
  const auto& table = dofTable();
  size_t clamped = 0;
  for (size_t r = 0; r < batch.count; ++r) {
    float* pose = batch.pose(r);
    for (int i = 0; i < kNumDofs; ++i) {
      const DofLimit lim = profile.limits[i];
      float& v = pose[i];
      if (v >= lim.lo && v <= lim.hi) continue;
      std::string where =
          path + ": row " + std::to_string(r + 1) + ", column '" + table[i].name + "': ";
      // A NaN cannot be clamped meaningfully (readPoses never returns one).
      if (!std::isfinite(v)) throw Error(where + "not finite");
      if (!clamp)
        throw Error(where + "value " + floatText(v) + " outside the joint limits [" +
                    floatText(lim.lo) + ", " + floatText(lim.hi) + "] (use --clamp to clamp)");
      v = std::clamp(v, lim.lo, lim.hi);
      ++clamped;
    }
  }
  return clamped;
}

} // namespace hs
