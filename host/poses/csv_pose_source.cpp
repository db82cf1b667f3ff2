// The CSV pose reader: a header of DOF names, then one pose per line, read line by line through
// a fixed buffer (see openPoseFile in host/poses/pose_source.h for the rules).
#include "host/poses/file_pose_source.h"

#include "host/util/error.h"

#include <algorithm>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <sys/stat.h>
#include <system_error>
#include <unordered_map>
#include <vector>

namespace hs {

namespace {

constexpr std::string_view kIdColumn = "id";
// A sequence frame's timestamp (handsynth sample --mode sequence), seconds, >= 0.
constexpr std::string_view kTimeColumn = "time_s";
constexpr int kTimeDof = -2;
// Hand-shape factor k (host/model/shape.h) is column code kShapeDof - k.
constexpr int kShapeDof = -100;
// DOF d of the second hand (the left_* columns) is column code kSecondDof + d.
constexpr int kSecondDof = 1000;
constexpr std::string_view kSecondPrefix = "left_";
constexpr size_t kReadBufferBytes = size_t(1) << 16;

bool isBlankChar(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && isBlankChar(s.front())) s.remove_prefix(1);
  while (!s.empty() && isBlankChar(s.back())) s.remove_suffix(1);
  return s;
}

// Parse a whole field as a number; on failure returns what is wrong with it.
const char* parseNumber(std::string_view field, double& out) {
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
  out = v;
  return nullptr;
}

// The same as a float in file units.
const char* parseNumber(std::string_view field, float& out) {
  double v = 0;
  const char* problem = parseNumber(field, v);
  if (!problem) out = float(v);
  return problem;
}

// Whether `s` is well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, at most
// U+10FFFF).
bool isValidUtf8(std::string_view s) {
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    size_t n = 0;
    uint32_t cp = 0;
    if (c >= 0xC2 && c <= 0xDF)
      n = 1, cp = c & 0x1F;
    else if (c >= 0xE0 && c <= 0xEF)
      n = 2, cp = c & 0x0F;
    else if (c >= 0xF0 && c <= 0xF4)
      n = 3, cp = c & 0x07;
    else
      return false; // a continuation byte first, an overlong lead (C0, C1) or past U+10FFFF
    if (s.size() - i <= n) return false; // cut short
    for (size_t k = 1; k <= n; ++k) {
      const unsigned char cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (cc & 0x3F);
    }
    if ((n == 2 && cp < 0x800) || (n == 3 && cp < 0x10000) || cp > 0x10FFFF ||
        (cp >= 0xD800 && cp <= 0xDFFF))
      return false; // overlong, past U+10FFFF, or a surrogate
    i += n + 1;
  }
  return true;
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

// Physical lines of a file through a fixed read buffer. A line is a view into the buffer, or
// into `carry_` when it spans a refill; valid until the next call.
class LineReader {
public:
  LineReader(std::FILE* file, const std::string& path)
      : file_(file), path_(path), buf_(kReadBufferBytes) {}

  // The next line without its '\n' and one trailing '\r'; false at the end of the file.
  bool next(std::string_view& line) {
    carry_.clear();
    for (;;) {
      if (pos_ == end_ && !fill()) {
        if (carry_.empty()) return false; // "a\n" ends after "a", like readFile + split
        line = carry_;
        break;
      }
      const char* begin = buf_.data() + pos_;
      const char* nl = static_cast<const char*>(std::memchr(begin, '\n', end_ - pos_));
      if (nl) {
        size_t len = size_t(nl - begin);
        if (carry_.empty()) {
          line = std::string_view(begin, len);
        } else {
          carry_.append(begin, len);
          line = carry_;
        }
        pos_ += len + 1;
        break;
      }
      carry_.append(begin, end_ - pos_);
      pos_ = end_;
    }
    ++line_no_;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return true;
  }

  size_t lineNo() const { return line_no_; } // 1-based, of the last line returned
  uint64_t consumed() const { return fetched_ - (end_ - pos_); } // bytes taken from the file

private:
  bool fill() {
    if (eof_) return false;
    size_t n = readSome(file_, path_, buf_.data(), buf_.size());
    fetched_ += n;
    if (n < buf_.size()) eof_ = true;
    pos_ = 0;
    end_ = n;
    // UTF-8 BOM from spreadsheets (fread fills the whole buffer unless the file is shorter).
    if (first_fill_ && n >= 3 && std::memcmp(buf_.data(), "\xEF\xBB\xBF", 3) == 0) pos_ = 3;
    first_fill_ = false;
    return pos_ < end_;
  }

  std::FILE* file_;
  const std::string& path_;
  std::vector<char> buf_;
  size_t pos_ = 0, end_ = 0, line_no_ = 0;
  uint64_t fetched_ = 0;
  bool eof_ = false, first_fill_ = true;
  std::string carry_;
};

// CSV fields are plain: no quoting, so no commas or newlines inside a field (ids included).
class CsvPoseSource final : public FilePoseSource {
public:
  CsvPoseSource(const std::string& path, const HandProfile& profile, const PoseFileOptions& options)
      : FilePoseSource(path, profile, options), path_(this->path()), rest_(rest()),
        lines_(file(), this->path()) {
    allow_duplicate_ids_ = options.allow_duplicate_ids;
    struct stat st;
    if (::fstat(::fileno(file()), &st) == 0 && S_ISREG(st.st_mode)) {
      file_size_ = uint64_t(st.st_size);
      rows_in_file_ = countRows(path);
    }
    const std::string empty_file =
        path + ": empty file (expected a header line of DOF names, then one pose per line)";
    std::string_view header;
    if (!lines_.next(header)) throw Error(empty_file);
    splitFields(header, fields_);
    if (fields_.empty()) {
      // Blank first line: the file is empty if every line is blank.
      std::string_view line;
      while (lines_.next(line))
        if (!trim(line).empty())
          throw Error(path + ": header (line 1) is blank (expected DOF names separated by commas)");
      throw Error(empty_file);
    }
    parseHeader();
    has_times_ = std::find(column_dof_.begin(), column_dof_.end(), kTimeDof) != column_dof_.end();
    // Trailing blank lines are ignored, so "header only" is known once a non-blank line shows.
    have_line_ = advance();
    if (!have_line_)
      throw Error(path + ": header only, no data rows (expected one pose per line after it)");
  }

  void readRows(PoseBatch& out, size_t max_rows) override {
    reserve(out, max_rows);
    size_t taken = 0;
    while (taken < max_rows && have_line_) {
      ++rows_;
      // A blank line before the last data line is an error row.
      if (blanks_ > 0)
        throw Error(where(first_blank_line_) + ": expected " + std::to_string(num_fields_) +
                    " fields, found 0");
      parseRow(out);
      ++out.count;
      ++taken;
      have_line_ = advance();
    }
  }

  // Rows before the range: counted (for row numbers), not parsed.
  size_t skipRows(size_t n) override {
    size_t skipped = 0;
    while (skipped < n && have_line_) {
      ++rows_;
      ++skipped;
      have_line_ = advance();
    }
    return skipped;
  }

  size_t rowsInFile() const override { return rows_in_file_; }
  bool hasShapes() const override { return has_shapes_; }
  bool hasSecondHand() const override { return has_second_; }
  bool hasTimes() const override { return has_times_; }

private:
  // Data rows of a regular file: its non-blank lines after the first, counted in blocks in a
  // separate pass (for progress and ETA only; a pipe is not counted, it can be read once).
  static size_t countRows(const std::string& path) {
    FilePtr f(std::fopen(path.c_str(), "rb"));
    if (!f) return 0;
    std::vector<char> buf(1 << 20);
    size_t lines = 0, n;
    bool content = false; // the current line has a non-blank character
    while ((n = std::fread(buf.data(), 1, buf.size(), f.get())) > 0)
      for (size_t i = 0; i < n; ++i) {
        const char c = buf[i];
        if (c == '\n') {
          lines += content;
          content = false;
        } else if (!isBlankChar(c)) {
          content = true;
        }
      }
    lines += content;
    return lines > 0 ? lines - 1 : 0;
  }

  // Header: column k -> DOF index, or -1 for the id column.
  void parseHeader() {
    num_fields_ = fields_.size();
    column_dof_.resize(num_fields_);
    column_name_.resize(num_fields_);
    std::array<bool, kNumDofs> seen{};
    std::array<bool, kShapeDims> shape_seen{};
    std::array<bool, kNumDofs> second_seen{};
    int id_column = -1, time_column = -1;
    for (size_t k = 0; k < num_fields_; ++k) {
      std::string_view name = fields_[k];
      column_name_[k] = std::string(name);
      std::string where =
          path_ + ": header, column " + std::to_string(k + 1) + " '" + column_name_[k] + "': ";
      if (name == kIdColumn) {
        if (id_column >= 0) throw Error(where + "duplicate column");
        id_column = int(k);
        column_dof_[k] = -1;
        continue;
      }
      if (name == kTimeColumn) {
        if (time_column >= 0) throw Error(where + "duplicate column");
        time_column = int(k);
        column_dof_[k] = kTimeDof;
        continue;
      }
      if (const int shape = findShape(name); shape >= 0) {
        if (shape_seen[size_t(shape)]) throw Error(where + "duplicate column");
        shape_seen[size_t(shape)] = true;
        has_shapes_ = true;
        column_dof_[k] = kShapeDof - shape;
        continue;
      }
      if (name.substr(0, kSecondPrefix.size()) == kSecondPrefix) {
        const int second = findDof(name.substr(kSecondPrefix.size()));
        if (second < 0) throw Error(where + "unknown DOF after left_ (see 'handsynth dofs')");
        if (second_seen[size_t(second)]) throw Error(where + "duplicate column");
        second_seen[size_t(second)] = true;
        has_second_ = true;
        column_dof_[k] = kSecondDof + second;
        continue;
      }
      int dof = findDof(name);
      if (dof < 0)
        throw Error(where + "unknown DOF (see 'handsynth dofs') or shape factor (shape_*)");
      if (seen[dof]) throw Error(where + "duplicate column");
      seen[dof] = true;
      column_dof_[k] = dof;
    }
    // A second hand is all of it or nothing: every left_* column, or none.
    if (has_second_)
      for (int d = 0; d < kNumDofs; ++d)
        if (!second_seen[size_t(d)])
          throw Error(path_ + ": header: the second hand's column 'left_" +
                      std::string(dofTable()[size_t(d)].name) +
                      "' is missing (a second hand needs every left_* DOF column)");
  }

  // Growing a large batch row by row costs more than parsing it (copies and page faults), so
  // reserve once: the rows left estimated from the bytes left and this line's length, at most
  // what could fit in them (every field at least one character), and at most max_rows.
  void reserve(PoseBatch& out, size_t max_rows) {
    if (!have_line_) return;
    size_t rows = max_rows;
    if (file_size_ > 0) {
      const uint64_t left = file_size_ - std::min(file_size_, lines_.consumed()) + line_.size() + 1;
      const uint64_t guess = left / (line_.size() + 1) + left / (8 * (line_.size() + 1)) + 1;
      const uint64_t bound = left / (2 * num_fields_ - 1) + 1;
      rows = size_t(std::min<uint64_t>(rows, std::min(guess, bound)));
    } else {
      rows = std::min<size_t>(rows, 1024); // a pipe: no size to go by
    }
    out.values.reserve(out.values.size() + rows * kNumDofs);
    out.ids.reserve(out.ids.size() + rows);
    if (has_shapes_) out.shapes.reserve(out.shapes.size() + rows * kShapeDims);
    if (has_second_) out.second.reserve(out.second.size() + rows * kNumDofs);
  }

  // Moves to the next non-blank line, counting the blank lines skipped; false at the end.
  bool advance() {
    blanks_ = 0;
    std::string_view line;
    while (lines_.next(line)) {
      if (!trim(line).empty()) {
        line_ = line;
        line_no_ = lines_.lineNo();
        return true;
      }
      if (blanks_++ == 0) first_blank_line_ = lines_.lineNo();
    }
    return false;
  }

  std::string where(size_t line_no) const {
    return path_ + ": row " + std::to_string(rows_) + " (line " + std::to_string(line_no) + ")";
  }

  // Appends line_ as one pose (missing columns at the rest value), or throws appending nothing.
  void parseRow(PoseBatch& out) {
    splitFields(line_, fields_);
    if (fields_.size() != num_fields_)
      throw Error(where(line_no_) + ": expected " + std::to_string(num_fields_) +
                  " fields, found " + std::to_string(fields_.size()));
    const size_t base = out.values.size(), shape_base = out.shapes.size();
    const size_t second_base = out.second.size();
    out.values.insert(out.values.end(), rest_.begin(), rest_.end());
    if (has_shapes_) out.shapes.insert(out.shapes.end(), size_t(kShapeDims), 1.0f);
    if (has_second_) out.second.insert(out.second.end(), rest_.begin(), rest_.end());
    float* pose = out.values.data() + base;
    std::string id;
    double time = 0;
    for (size_t k = 0; k < num_fields_; ++k) {
      const char* problem = nullptr;
      if (column_dof_[k] == kTimeDof) {
        problem = parseNumber(fields_[k], time);
        if (!problem && !(time >= 0)) problem = "a timestamp must be >= 0";
      } else if (column_dof_[k] >= kSecondDof) {
        problem =
            parseNumber(fields_[k], out.second[second_base + size_t(column_dof_[k] - kSecondDof)]);
      } else if (column_dof_[k] <= kShapeDof) {
        problem =
            parseNumber(fields_[k], out.shapes[shape_base + size_t(kShapeDof - column_dof_[k])]);
      } else if (column_dof_[k] < 0) {
        if (fields_[k].find('"') != std::string_view::npos)
          problem = "quoted fields are not supported";
        else if (!isValidUtf8(fields_[k]))
          problem = "not valid UTF-8 (ids are written into the JSON manifest)";
        else
          id = std::string(fields_[k]);
      } else {
        problem = parseNumber(fields_[k], pose[column_dof_[k]]);
      }
      if (problem) {
        out.values.resize(base);
        out.shapes.resize(shape_base);
        out.second.resize(second_base);
        std::string what = problem;
        if (!fields_[k].empty() && std::strcmp(problem, "empty field") != 0 &&
            std::strncmp(problem, "not valid UTF-8", 15) != 0) // never echo invalid bytes
          what += " ('" + std::string(fields_[k]) + "')";
        throw Error(where(line_no_) + ", column '" + column_name_[k] + "': " + what);
      }
    }
    if (!id.empty() && !allow_duplicate_ids_) {
      // An id names a pose in the manifest: two poses with one id is an error unless asked for.
      const auto [it, fresh] = first_row_of_id_.emplace(id, rows_);
      if (!fresh) {
        out.values.resize(base);
        out.shapes.resize(shape_base);
        out.second.resize(second_base);
        throw Error(where(line_no_) + ", column 'id': duplicate id '" + id + "' (first at row " +
                    std::to_string(it->second) + "; --allow-duplicate-ids to accept)");
      }
    }
    out.ids.push_back(std::move(id));
    if (has_times_) out.times.push_back(time);
  }

  const std::string& path_;
  const std::array<float, kNumDofs>& rest_;
  LineReader lines_;
  std::vector<std::string_view> fields_;
  size_t num_fields_ = 0;
  std::vector<int> column_dof_;
  std::vector<std::string> column_name_;
  std::string_view line_; // the next data line (valid until lines_ moves on)
  bool have_line_ = false;
  bool has_shapes_ = false, has_times_ = false; // a shape_* / the time_s column is present
  bool has_second_ = false;                     // the left_* columns are
  bool allow_duplicate_ids_ = false;
  std::unordered_map<std::string, size_t> first_row_of_id_; // id -> its 1-based data row
  size_t line_no_ = 0, blanks_ = 0, first_blank_line_ = 0;
  uint64_t file_size_ = 0; // 0 when unknown
  size_t rows_in_file_ = 0;
  size_t rows_ = 0; // data rows started, blank error rows included: the 1-based current row
};

} // namespace

std::unique_ptr<FilePoseSource> makeCsvPoseSource(const std::string& path,
                                                  const HandProfile& profile,
                                                  const PoseFileOptions& options) {
  return std::make_unique<CsvPoseSource>(path, profile, options);
}

} // namespace hs
