// The .npy pose reader: float32 or float64 rows of kNumDofs values (then, optionally, the
// kShapeDims hand-shape factors), read in chunks (see
// openPoseFile in host/poses/pose_source.h for the rules; the header by host/util/npy.h).
#include "host/poses/file_pose_source.h"

#include "host/util/error.h"
#include "host/util/npy.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <sys/stat.h>
#include <vector>

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "npy_pose_source.cpp reads little-endian .npy data by memcpy; port it for this host"
#endif

namespace hs {

namespace {

constexpr size_t kReadBufferBytes = size_t(1) << 16;
// float64 rows are converted through a staging buffer of at most this many rows.
constexpr size_t kStageRows = 1024;

class NpyPoseSource final : public FilePoseSource {
public:
  NpyPoseSource(const std::string& path, const HandProfile& profile, const PoseFileOptions& options)
      : FilePoseSource(path, profile, options), file_(file()), path_(this->path()) {
    std::FILE* file = file_;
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
    const size_t with_shapes = size_t(kNumDofs + kShapeDims);
    if (shape.size() != 2 || (shape[1] != size_t(kNumDofs) && shape[1] != with_shapes) ||
        shape[0] == 0)
      throw Error(path + ": shape " + npyShapeText(shape) + " not supported (expected (N, " +
                  std::to_string(kNumDofs) + "), or (N, " + std::to_string(with_shapes) +
                  ") with the hand-shape factors, with N >= 1)");
    total_ = shape[0];
    cols_ = shape[1];
    expected_bytes_ = header.data_size;
    if (file_size) {
      checkDataSize(*file_size - std::min<uint64_t>(*file_size, header.data_offset));
      size_checked_ = true;
    }
  }

  void readRows(PoseBatch& out, size_t max_rows) override {
    const size_t n = std::min(max_rows, total_ - rows_);
    const size_t first = out.count;
    out.values.resize((first + n) * kNumDofs);
    out.ids.resize(first + n);
    if (hasShapes()) out.shapes.resize((first + n) * kShapeDims);
    if (item_size_ == 4 && cols_ == size_t(kNumDofs)) {
      // Little-endian float32 rows of DOFs are the in-memory layout: read straight in.
      float* dst = out.values.data() + first * kNumDofs;
      readData(dst, n * kNumDofs * 4, out, first);
      convert<float>(dst, n, out, first);
    } else {
      stage_.resize(std::min(n, kStageRows) * cols_ * item_size_ / sizeof(double) + 1);
      for (size_t done = 0; done < n;) {
        size_t m = std::min(n - done, kStageRows);
        readData(stage_.data(), m * cols_ * item_size_, out, first + done);
        if (item_size_ == 4)
          convert<float>(reinterpret_cast<const float*>(stage_.data()), m, out, first + done);
        else
          convert<double>(stage_.data(), m, out, first + done);
        done += m;
      }
    }
    checkEnd();
  }

private:
  // At the last row, a file without a size up front (a pipe) is checked for trailing bytes.
  void checkEnd() {
    if (rows_ == total_ && !size_checked_) {
      // No size up front: count what follows the data (bounded reads).
      size_t extra = head_.size() - head_pos_;
      char sink[4096];
      for (size_t got; (got = readSome(file_, path_, sink, sizeof sink)) > 0;) extra += got;
      size_checked_ = true;
      checkDataSize(expected_bytes_ + extra);
    }
  }

  // Rows before the range: read through (a pipe cannot seek) and dropped, truncation checked.
  size_t skipRows(size_t n) override {
    n = std::min(n, total_);
    PoseBatch scratch;
    for (size_t done = 0; done < n;) {
      size_t m = std::min(n - done, kStageRows);
      stage_.resize(m * cols_ * item_size_ / sizeof(double) + 1);
      readData(stage_.data(), m * cols_ * item_size_, scratch, 0);
      done += m;
      rows_ += m;
    }
    checkEnd();
    return n;
  }

  size_t rowsInFile() const override { return total_; }
  bool hasShapes() const override { return cols_ != size_t(kNumDofs); }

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
    if (bytes == 0) return; // an empty range: dst may be null (memcpy must not see it)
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

  // Checks m rows of cols_ values at `src` and stores them as batch rows out_row.. (in place
  // when src is the batch's own DOFs; rows_ counts them); the first non-finite value ends the
  // chunk.
  template <class T> void convert(const T* src, size_t m, PoseBatch& out, size_t out_row) {
    for (size_t i = 0; i < m * cols_; ++i) {
      const double v = double(src[i]);
      const char* problem = !std::isfinite(v)                ? "not finite"
                            : std::fabs(v) > double(FLT_MAX) ? "outside the float32 range"
                                                             : nullptr;
      const size_t r = i / cols_, c = i % cols_;
      if (problem) {
        truncateBatch(out, out_row + r);
        throw Error(
            path_ + ": row " + std::to_string(rows_ + r + 1) + ", column " + std::to_string(c + 1) +
            " '" +
            (c < size_t(kNumDofs) ? dofTable()[c].name : shapeTable()[c - size_t(kNumDofs)].name) +
            "': " + problem);
      }
      if (c < size_t(kNumDofs))
        out.values[(out_row + r) * kNumDofs + c] = float(v);
      else
        out.shapes[(out_row + r) * kShapeDims + (c - size_t(kNumDofs))] = float(v);
    }
    rows_ += m;
    out.count = out_row + m;
  }

  std::FILE* file_;
  const std::string& path_;
  size_t item_size_ = 0, total_ = 0, cols_ = 0, rows_ = 0, expected_bytes_ = 0, data_read_ = 0;
  bool size_checked_ = false;
  std::vector<double> stage_;
  std::string head_; // the first block of the file: header, then the first data bytes
  size_t head_pos_ = 0;
};

} // namespace

std::unique_ptr<FilePoseSource> makeNpyPoseSource(const std::string& path,
                                                  const HandProfile& profile,
                                                  const PoseFileOptions& options) {
  return std::make_unique<NpyPoseSource>(path, profile, options);
}

} // namespace hs
