// The shared half of the pose-file readers: limits, row range, sticky errors (see
// file_pose_source.h), and the factory openPoseFile.
#include "host/poses/file_pose_source.h"

#include "host/poses/pose_io.h"
#include "host/util/error.h"
#include "host/util/names.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <unistd.h>

namespace hs {

namespace {

constexpr size_t kNoRow = SIZE_MAX;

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

// A bad value's error: OutOfRangeError for a finite value outside its range (clamping would
// take it), else Error.
[[noreturn]] void raiseLimitError(const std::string& message, bool out_of_range) {
  if (out_of_range) throw OutOfRangeError(message);
  throw Error(message);
}

struct LimitCheck {
  size_t clamped = 0;
  size_t bad_row = kNoRow; // batch row of the first bad value, kNoRow if none
  std::string message;
  bool out_of_range = false; // finite and outside its range: clamping would have taken it

  [[noreturn]] void raise() const { raiseLimitError(message, out_of_range); }
};

// applyLimits' logic with the batch's first row at absolute 0-based row `first_row`; stops at
// the first bad value instead of throwing, so a source can still hand out the rows before it.
LimitCheck checkLimits(PoseBatch& batch, const std::array<DofLimit, kNumDofs>& limits,
                       const std::vector<CoupledLimit>& coupled, bool clamp,
                       const std::string& path, size_t first_row) {
  const auto& table = dofTable();
  LimitCheck result;
  // One hand's DOFs of row r (the second hand's columns are named with `prefix`): false, with
  // `result` filled, at the first bad value.
  auto checkPose = [&](float* pose, size_t r, const char* prefix) {
    for (int i = 0; i < kNumDofs; ++i) {
      const DofLimit lim = limits[i];
      float& v = pose[i];
      if (v >= lim.lo && v <= lim.hi) continue;
      std::string where = path + ": row " + std::to_string(first_row + r + 1) + ", column '" +
                          prefix + table[i].name + "': ";
      // A NaN cannot be clamped meaningfully (the parsers never return one).
      if (!std::isfinite(v) || !clamp) {
        result.bad_row = r;
        result.out_of_range = std::isfinite(v);
        result.message = !std::isfinite(v) ? where + "not finite"
                                           : where + "value " + floatText(v) +
                                                 " outside the joint limits [" + floatText(lim.lo) +
                                                 ", " + floatText(lim.hi) + "] (clamping is off)";
        return false;
      }
      v = std::clamp(v, lim.lo, lim.hi);
      ++result.clamped;
    }
    // Coupled limits, after the single ones (the `by` value is inside its own limits, clamped
    // when clamping is on): clamping lowers the coupled DOF to its limit at that `by` value.
    for (const CoupledLimit& c : coupled) {
      float& v = pose[c.dof];
      const float by = pose[c.by];
      const DofLimit& own = limits[size_t(c.dof)];
      const float hi = std::max(own.lo, std::min(own.hi, c.upperAt(by)));
      if (v <= hi) continue;
      if (!clamp) {
        const std::string name = std::string(prefix) + table[size_t(c.dof)].name;
        const std::string by_name = std::string(prefix) + table[size_t(c.by)].name;
        result.bad_row = r;
        result.out_of_range = true;
        result.message = path + ": row " + std::to_string(first_row + r + 1) + ", columns '" +
                         name + "' and '" + by_name + "': " + name + " " + floatText(v) +
                         " above its coupled limit " + floatText(hi) + " at " + by_name + " " +
                         floatText(by) + " (clamping is off)";
        return false;
      }
      v = hi;
      ++result.clamped;
    }
    return true;
  };
  for (size_t r = 0; r < batch.count; ++r) {
    // Shape factors (host/model/shape.h) first: they come after the DOFs only in .npy rows.
    if (!batch.shapes.empty()) {
      float* shape = batch.shapes.data() + r * kShapeDims;
      for (int i = 0; i < kShapeDims; ++i) {
        float& v = shape[i];
        if (v >= kShapeMin && v <= kShapeMax) continue;
        if (!std::isfinite(v) || !clamp) {
          result.bad_row = r;
          result.out_of_range = std::isfinite(v);
          result.message =
              path + ": row " + std::to_string(first_row + r + 1) + ", column '" +
              shapeTable()[size_t(i)].name + "': " +
              (!std::isfinite(v) ? "not finite"
                                 : "factor " + floatText(v) + " outside the shape range [" +
                                       floatText(kShapeMin) + ", " + floatText(kShapeMax) +
                                       "] (clamping is off)");
          return result;
        }
        v = std::clamp(v, kShapeMin, kShapeMax);
        ++result.clamped;
      }
    }
    if (!checkPose(batch.pose(r), r, "")) return result;
    if (!batch.second.empty() && !checkPose(batch.secondPose(r), r, "left_")) return result;
  }
  return result;
}

} // namespace

[[noreturn]] void throwCannotRead(const std::string& path, int err) {
  // Same wording as readFile (host/util/file_util.h).
  throw Error(path + ": cannot read: " + std::strerror(err ? err : EIO));
}

size_t readSome(std::FILE* file, const std::string& path, void* data, size_t size) {
  errno = 0;
  size_t n = std::fread(data, 1, size, file);
  if (n < size && std::ferror(file)) throwCannotRead(path, errno); // a directory fails here
  return n;
}

void truncateBatch(PoseBatch& batch, size_t count) {
  batch.count = count;
  batch.values.resize(count * kNumDofs);
  batch.ids.resize(count);
  if (!batch.shapes.empty()) batch.shapes.resize(count * kShapeDims);
  if (!batch.times.empty()) batch.times.resize(count);
  if (!batch.second.empty()) batch.second.resize(count * kNumDofs);
}

FilePoseSource::FilePoseSource(const std::string& path, const HandProfile& profile,
                               const PoseFileOptions& options)
    : path_(path == "-" ? std::string("<stdin>") : path), rest_(profile.rest),
      limits_(profile.limits), coupled_(profile.coupled), options_(options) {
  // "-": standard input (a pipe, read once, like any non-regular input).
  if (path == "-") {
    const int fd = ::dup(0);
    file_.reset(fd >= 0 ? ::fdopen(fd, "rb") : nullptr);
    if (!file_) throwCannotRead(path_, errno);
    return;
  }
  file_.reset(std::fopen(path.c_str(), "rb"));
  if (!file_) throwCannotRead(path, errno);
}

void FilePoseSource::seekToFirst() {
  skipped_ = skipRows(options_.first);
  if (skipped_ < options_.first) options_.count = 0; // the range starts after the end
}

size_t FilePoseSource::totalHint() const {
  const size_t rows = rowsInFile();
  if (rows == 0) return 0;
  return std::min(options_.count, rows - std::min(rows, options_.first));
}

void FilePoseSource::next(PoseBatch& out, size_t max_poses) {
  out.count = 0;
  out.values.clear(); // keeps capacity: a reused batch allocates nothing once warmed up
  out.ids.clear();
  out.shapes.clear();
  out.times.clear();
  out.second.clear();
  if (error_) raiseLimitError(*error_, error_out_of_range_);
  // All or nothing per chunk: a chunk with a bad row throws and returns none of its rows, so a
  // consumer never sees part of the chunk the error is in (generate writes nothing for it).
  const size_t rows = std::min(max_poses, options_.count - std::min(options_.count, rows_read_));
  if (rows > 0) {
    try {
      readRows(out, rows);
    } catch (const Error& e) {
      error_ = e.what(); // `out` still holds the good rows before it, for the limit check
    }
  }
  LimitCheck check = checkLimits(out, limits_, coupled_, options_.clamp, path_, nextIndex());
  if (check.bad_row != kNoRow) { // an earlier row
    error_ = std::move(check.message);
    error_out_of_range_ = check.out_of_range;
  }
  if (error_) {
    truncateBatch(out, 0);
    raiseLimitError(*error_, error_out_of_range_);
  }
  clamped_ += check.clamped;
  rows_read_ += out.count;
}

const std::vector<std::string>& poseFormatNames() {
  static const std::vector<std::string> names = {"csv", "npy"};
  return names;
}

std::unique_ptr<PoseSource> openPoseFile(const std::string& path, const HandProfile& profile,
                                         const PoseFileOptions& options) {
  std::unique_ptr<FilePoseSource> source;
  const std::string& format = options.format;
  const std::vector<std::string>& names = poseFormatNames(); // csv, npy
  if (path == "-" && format.empty())
    throw Error("--poses -: give the format of standard input with --format " +
                joinNames(names, "|"));
  auto is = [&](const std::string& name) {
    return format == name || (format.empty() && endsWithIgnoreCase(path, "." + name));
  };
  if (is(names[0]))
    source = makeCsvPoseSource(path, profile, options);
  else if (is(names[1]))
    source = makeNpyPoseSource(path, profile, options);
  else
    throw Error(path + ": unknown pose file type (expected a ." + joinNames(names, " or .") +
                " file)");
  source->seekToFirst();
  return source;
}

PoseBatch readPoses(const std::string& path, const HandProfile& profile) {
  // readPoses does not check limits (applyLimits does, separately): let every value through.
  HandProfile unlimited = profile;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  for (DofLimit& limit : unlimited.limits) limit = {-kInf, kInf};
  unlimited.coupled.clear();
  std::unique_ptr<PoseSource> source = openPoseFile(path, unlimited);
  PoseBatch batch;
  source->next(batch, SIZE_MAX); // the whole file as one chunk
  return batch;
}

size_t applyLimits(PoseBatch& batch, const HandProfile& profile, bool clamp,
                   const std::string& path) {
  LimitCheck check = checkLimits(batch, profile.limits, profile.coupled, clamp, path, 0);
  if (check.bad_row != kNoRow) check.raise();
  return check.clamped;
}

} // namespace hs
