// The one pose-file parser: PoseStream reads a chunk at a time, and readPoses (host/pose_io.cpp)
// is a PoseStream read to the end. applyLimits lives here too, so the whole-file check and the
// per-chunk check are the same code (the stream needs absolute row numbers in its messages).
#include "host/pose_stream.h"

#include "host/error.h"
#include "host/mesh_io.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string_view>
#include <sys/stat.h>
#include <system_error>
#include <vector>

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "pose_stream.cpp reads little-endian .npy data by memcpy; port it for this host"
#endif

namespace hs {

namespace {

constexpr std::string_view kIdColumn = "id";
constexpr size_t kReadBufferBytes = size_t(1) << 16;
constexpr size_t kNoRow = SIZE_MAX;
// float64 rows are converted through a staging buffer of at most this many rows.
constexpr size_t kStageRows = 1024;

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

// Same wording as readFile (host/file_util.h).
[[noreturn]] void cannotRead(const std::string& path, int err) {
  throw Error(path + ": cannot read: " + std::strerror(err ? err : EIO));
}

// fread that retries short reads; returns fewer than `size` bytes only at the end of the file.
size_t readSome(std::FILE* file, const std::string& path, void* data, size_t size) {
  errno = 0;
  size_t n = std::fread(data, 1, size, file);
  if (n < size && std::ferror(file)) cannotRead(path, errno); // a directory fails here
  return n;
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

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

// Drops rows from `count` on (a chunk cut short by a bad row).
void truncateBatch(PoseBatch& batch, size_t count) {
  batch.count = count;
  batch.values.resize(count * kNumDofs);
  batch.ids.resize(count);
}

struct LimitCheck {
  size_t clamped = 0;
  size_t bad_row = kNoRow; // batch row of the first bad value, kNoRow if none
  std::string message;
};

// applyLimits' logic with the batch's first row at absolute 0-based row `first_row`; stops at
// the first bad value instead of throwing, so a stream can still hand out the rows before it.
LimitCheck checkLimits(PoseBatch& batch, const std::array<DofLimit, kNumDofs>& limits, bool clamp,
                       const std::string& path, size_t first_row) {
  const auto& table = dofTable();
  LimitCheck result;
  for (size_t r = 0; r < batch.count; ++r) {
    float* pose = batch.pose(r);
    for (int i = 0; i < kNumDofs; ++i) {
      const DofLimit lim = limits[i];
      float& v = pose[i];
      if (v >= lim.lo && v <= lim.hi) continue;
      std::string where = path + ": row " + std::to_string(first_row + r + 1) + ", column '" +
                          table[i].name + "': ";
      // A NaN cannot be clamped meaningfully (the parsers never return one).
      if (!std::isfinite(v) || !clamp) {
        result.bad_row = r;
        result.message = !std::isfinite(v)
                             ? where + "not finite"
                             : where + "value " + floatText(v) + " outside the joint limits [" +
                                   floatText(lim.lo) + ", " + floatText(lim.hi) +
                                   "] (use --clamp to clamp)";
        return result;
      }
      v = std::clamp(v, lim.lo, lim.hi);
      ++result.clamped;
    }
  }
  return result;
}

// A file format's rows, read in order.
class RowSource {
public:
  virtual ~RowSource() = default;
  // Appends up to max_rows complete rows to `out` (out.count grows with each). On a bad row
  // throws hs::Error, leaving `out` with the good rows read before it (so an earlier limit
  // error in the same chunk can be reported first).
  virtual void read(PoseBatch& out, size_t max_rows) = 0;
  virtual size_t knownTotal() const = 0;
};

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
class CsvSource final : public RowSource {
public:
  CsvSource(std::FILE* file, const std::string& path, const std::array<float, kNumDofs>& rest)
      : path_(path), rest_(rest), lines_(file, path) {
    struct stat st;
    if (::fstat(::fileno(file), &st) == 0 && S_ISREG(st.st_mode)) file_size_ = uint64_t(st.st_size);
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
    // Trailing blank lines are ignored, so "header only" is known once a non-blank line shows.
    have_line_ = advance();
    if (!have_line_)
      throw Error(path + ": header only, no data rows (expected one pose per line after it)");
  }

  void read(PoseBatch& out, size_t max_rows) override {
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

  size_t knownTotal() const override { return 0; }

private:
  // Header: column k -> DOF index, or -1 for the id column.
  void parseHeader() {
    num_fields_ = fields_.size();
    column_dof_.resize(num_fields_);
    column_name_.resize(num_fields_);
    std::array<bool, kNumDofs> seen{};
    int id_column = -1;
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
      int dof = findDof(name);
      if (dof < 0) throw Error(where + "unknown DOF (see 'handsynth dofs')");
      if (seen[dof]) throw Error(where + "duplicate column");
      seen[dof] = true;
      column_dof_[k] = dof;
    }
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
    const size_t base = out.values.size();
    out.values.insert(out.values.end(), rest_.begin(), rest_.end());
    float* pose = out.values.data() + base;
    std::string id;
    for (size_t k = 0; k < num_fields_; ++k) {
      const char* problem = nullptr;
      if (column_dof_[k] < 0) {
        if (fields_[k].find('"') != std::string_view::npos)
          problem = "quoted fields are not supported";
        else
          id = std::string(fields_[k]);
      } else {
        problem = parseNumber(fields_[k], pose[column_dof_[k]]);
      }
      if (problem) {
        out.values.resize(base);
        std::string what = problem;
        if (!fields_[k].empty() && std::strcmp(problem, "empty field") != 0)
          what += " ('" + std::string(fields_[k]) + "')";
        throw Error(where(line_no_) + ", column '" + column_name_[k] + "': " + what);
      }
    }
    out.ids.push_back(std::move(id));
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
  size_t line_no_ = 0, blanks_ = 0, first_blank_line_ = 0;
  uint64_t file_size_ = 0; // 0 when unknown
  size_t rows_ = 0;        // data rows started, blank error rows included: the 1-based current row
};

class NpySource final : public RowSource {
public:
  NpySource(std::FILE* file, const std::string& path) : file_(file), path_(path) {
    // The file size, when it has one, lets truncation show at open time (a pipe has none).
    struct stat st;
    std::optional<uint64_t> file_size;
    if (::fstat(::fileno(file), &st) == 0 && S_ISREG(st.st_mode)) file_size = uint64_t(st.st_size);

    // The header is parsed from the first block (a pose file's header is far shorter); the
    // data bytes read with it are used before reading on.
    head_.resize(kReadBufferBytes);
    head_.resize(readSome(file, path, head_.data(), head_.size()));
    NpyHeader header = parseNpyHeader(path, head_.data(), head_.size(), /*accept_int32=*/false);
    head_pos_ = header.data_offset;
    item_size_ = npyItemSize(header.type);
    const std::vector<size_t>& shape = header.shape;
    if (shape.size() != 2 || shape[1] != size_t(kNumDofs) || shape[0] == 0)
      throw Error(path + ": shape " + npyShapeText(shape) + " not supported (expected (N, " +
                  std::to_string(kNumDofs) + ") with N >= 1)");
    total_ = shape[0];
    expected_bytes_ = header.data_size;
    if (file_size) {
      checkDataSize(*file_size - std::min<uint64_t>(*file_size, header.data_offset));
      size_checked_ = true;
    }
  }

  void read(PoseBatch& out, size_t max_rows) override {
    const size_t n = std::min(max_rows, total_ - rows_);
    const size_t first = out.count;
    out.values.resize((first + n) * kNumDofs);
    out.ids.resize(first + n);
    float* dst = out.values.data() + first * kNumDofs;
    if (item_size_ == 4) {
      // Little-endian float32 is the in-memory layout: read straight into the batch.
      readData(dst, n * kNumDofs * 4, out, first);
      convert<float>(dst, dst, n, out, first);
    } else {
      stage_.resize(std::min(n, kStageRows) * kNumDofs);
      for (size_t done = 0; done < n;) {
        size_t m = std::min(n - done, kStageRows);
        readData(stage_.data(), m * kNumDofs * 8, out, first + done);
        convert<double>(stage_.data(), dst + done * kNumDofs, m, out, first + done);
        done += m;
      }
    }
    if (rows_ == total_ && !size_checked_) {
      // No size up front: count what follows the data (bounded reads).
      size_t extra = head_.size() - head_pos_;
      char sink[4096];
      for (size_t got; (got = readSome(file_, path_, sink, sizeof sink)) > 0;) extra += got;
      size_checked_ = true;
      checkDataSize(expected_bytes_ + extra);
    }
  }

  size_t knownTotal() const override { return total_; }

private:
  void checkDataSize(uint64_t actual) const {
    if (actual != expected_bytes_)
      throw Error(path_ +
                  (actual < expected_bytes_ ? ": truncated data" : ": extra bytes after the data") +
                  ": expected " + std::to_string(expected_bytes_) + " data bytes, found " +
                  std::to_string(actual));
  }

  // Reads rows' raw bytes; a short read (a pipe, or a file cut after open) is truncation.
  void readData(void* dst, size_t bytes, PoseBatch& out, size_t good_rows) {
    size_t got = std::min(bytes, head_.size() - head_pos_);
    std::memcpy(dst, head_.data() + head_pos_, got);
    head_pos_ += got;
    if (got < bytes) got += readSome(file_, path_, static_cast<char*>(dst) + got, bytes - got);
    data_read_ += got;
    if (got < bytes) {
      truncateBatch(out, good_rows);
      checkDataSize(data_read_);
    }
  }

  // Checks and stores m rows (rows_ counts them); the first non-finite value ends the chunk.
  template <class T>
  void convert(const T* src, float* dst, size_t m, PoseBatch& out, size_t out_row) {
    const auto& table = dofTable();
    for (size_t i = 0; i < m * kNumDofs; ++i) {
      const double v = double(src[i]);
      const char* problem = !std::isfinite(v)                ? "not finite"
                            : std::fabs(v) > double(FLT_MAX) ? "outside the float32 range"
                                                             : nullptr;
      if (problem) {
        const size_t r = i / kNumDofs, c = i % kNumDofs;
        truncateBatch(out, out_row + r);
        throw Error(path_ + ": row " + std::to_string(rows_ + r + 1) + ", column " +
                    std::to_string(c + 1) + " '" + table[c].name + "': " + problem);
      }
      dst[i] = float(v);
    }
    rows_ += m;
    out.count = out_row + m;
  }

  std::FILE* file_;
  const std::string& path_;
  size_t item_size_ = 0, total_ = 0, rows_ = 0, expected_bytes_ = 0, data_read_ = 0;
  bool size_checked_ = false;
  std::vector<double> stage_;
  std::string head_; // the first block of the file: header, then the first data bytes
  size_t head_pos_ = 0;
};

} // namespace

struct PoseStream::Impl {
  std::string path;
  std::array<float, kNumDofs> rest{};
  std::array<DofLimit, kNumDofs> limits{};
  bool clamp = false;
  FilePtr file;
  std::unique_ptr<RowSource> source;
  size_t rows_read = 0, clamped = 0;
  std::optional<std::string> error; // sticky: every later next() throws it again
};

PoseStream::PoseStream(const std::string& path, const HandProfile& profile, bool clamp)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.path = path;
  s.rest = profile.rest;
  s.limits = profile.limits;
  s.clamp = clamp;
  const bool csv = endsWithIgnoreCase(path, ".csv"), npy = endsWithIgnoreCase(path, ".npy");
  if (!csv && !npy) throw Error(path + ": unknown pose file type (expected a .csv or .npy file)");
  s.file.reset(std::fopen(path.c_str(), "rb"));
  if (!s.file) cannotRead(path, errno);
  if (csv)
    s.source = std::make_unique<CsvSource>(s.file.get(), s.path, s.rest);
  else
    s.source = std::make_unique<NpySource>(s.file.get(), s.path);
}

PoseStream::~PoseStream() = default;

void PoseStream::next(PoseBatch& out, size_t max_poses) {
  Impl& s = *impl_;
  out.count = 0;
  out.values.clear(); // keeps capacity: a reused batch allocates nothing once warmed up
  out.ids.clear();
  if (s.error) throw Error(*s.error);
  // All or nothing per chunk: a chunk with a bad row throws and returns none of its rows, so a
  // consumer never sees part of the chunk the error is in (generate writes nothing for it).
  try {
    s.source->read(out, max_poses);
  } catch (const Error& e) {
    s.error = e.what(); // `out` still holds the good rows before it, for the limit check
  }
  LimitCheck check = checkLimits(out, s.limits, s.clamp, s.path, s.rows_read);
  if (check.bad_row != kNoRow) s.error = std::move(check.message); // an earlier row
  if (s.error) {
    truncateBatch(out, 0);
    throw Error(*s.error);
  }
  s.clamped += check.clamped;
  s.rows_read += out.count;
}

size_t PoseStream::rowsRead() const {
  return impl_->rows_read;
}
size_t PoseStream::clampedCount() const {
  return impl_->clamped;
}
size_t PoseStream::knownTotal() const {
  return impl_->source->knownTotal();
}
const std::string& PoseStream::path() const {
  return impl_->path;
}

size_t applyLimits(PoseBatch& batch, const HandProfile& profile, bool clamp,
                   const std::string& path) {
  LimitCheck check = checkLimits(batch, profile.limits, clamp, path, 0);
  if (check.bad_row != kNoRow) throw Error(check.message);
  return check.clamped;
}

} // namespace hs
