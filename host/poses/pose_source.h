// handsynth: where the pipeline reads poses from. A PoseSource hands out chunks of poses in
// order, each pose with its global index in the whole input; the CSV and .npy file readers are
// two implementations (a sampler or a shard is another, or a row range of these).
#pragma once

#include "host/model/profile.h"
#include "host/poses/pose_batch.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hs {

class PoseSource {
public:
  virtual ~PoseSource() = default;

  // Fills `out` with up to max_poses poses (out.count == 0 at the end). A chunk is whole or
  // nothing: on a bad pose the call throws hs::Error (naming the input, the 1-based row and the
  // column) and returns none of the chunk's poses; chunks returned before stay valid, and every
  // later call throws the same error.
  virtual void next(PoseBatch& out, size_t max_poses) = 0;
  // Global 0-based index of the first pose the next call returns (the first pose of the range,
  // then advancing with every pose returned).
  virtual size_t nextIndex() const = 0;
  // How many poses the source gives in all, when known cheaply up front (for progress and ETA
  // only), else 0.
  virtual size_t totalHint() const = 0;
  // Whether every batch carries shapes (PoseBatch::shapes) and timestamps (PoseBatch::times).
  virtual bool hasShapes() const { return false; }
  virtual bool hasTimes() const { return false; }
  // The poses carry a second hand (PoseBatch::second: a CSV's left_* columns).
  virtual bool hasSecondHand() const { return false; }
  // Values clamped to the joint limits so far (0 for sources that never clamp).
  virtual size_t clampedCount() const { return 0; }
  // The input's name for messages (a file path).
  virtual const std::string& name() const = 0;
};

// Rows of a pose file to read, and what to do with values outside the joint limits.
struct PoseFileOptions {
  bool clamp = false;               // clamp to the profile's limits (else: error)
  size_t first = 0;                 // 0-based index of the first data row to read
  size_t count = SIZE_MAX;          // rows to read from `first` on (fewer when the file ends first)
  bool allow_duplicate_ids = false; // two rows with one CSV id: else an error naming both rows
  std::string format; // "csv" or "npy"; empty: from the file name's extension ("-" needs one)
};

// The pose file formats of PoseFileOptions::format, "csv" and "npy" (also the extensions).
const std::vector<std::string>& poseFormatNames();

// Opens a pose file by extension, or by options.format: ".csv" (read line by line) or ".npy"
// (chunked reads), memory bounded by the chunk, not the file. "-" is standard input (format
// required). Every input is read once, front to back (a pipe or FIFO included; only a regular
// file's rows are counted up front, for progress). Rules (docs/conventions.md "Pose files"):
//
// CSV: first line a header of DOF names (any order, any subset) and an optional `id` column;
// one pose per line; missing DOF columns take the profile's rest value. Errors name the file,
// the 1-based data row (and file line) and the column: unknown or duplicate column, wrong field
// count, empty / non-numeric / non-finite field, empty file or header only; an id that is not
// valid UTF-8, or one that an earlier row has (unless allow_duplicate_ids). Optional columns:
// `time_s` (a timestamp in seconds, >= 0) and the hand-shape factors `shape_*` (host/model/
// shape.h; missing ones are 1, each in [0.7, 1.3]).
// NPY: float32 or float64 little-endian, C order, shape (N, kNumDofs) in canonical column order,
// or (N, kNumDofs + kShapeDims): the DOFs, then the shape factors in canonical order.
// Errors: bad magic or header, other dtype or shape, truncated data, non-finite value.
//
// Values outside the profile's limits are an error naming the row and DOF, or clamped when
// options.clamp. Rows before options.first are skipped without parsing; row numbers in messages
// and global indices count from the start of the file. Throws hs::Error (file, reason) when the
// file cannot be opened or its header is bad.
std::unique_ptr<PoseSource> openPoseFile(const std::string& path, const HandProfile& profile,
                                         const PoseFileOptions& options = {});

} // namespace hs
