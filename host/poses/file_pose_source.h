// handsynth (internal to host/poses): the part the CSV and .npy pose readers share: the open
// file, the row range, the joint-limit check, the sticky error and the all-or-nothing chunk
// rule. Each format implements readRows / skipRows / rowsInFile.
#pragma once

#include "host/poses/pose_source.h"
#include "host/util/file_util.h"

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace hs {

class FilePoseSource : public PoseSource {
public:
  void next(PoseBatch& out, size_t max_poses) final;
  size_t nextIndex() const final { return options_.first + rows_read_; }
  size_t totalHint() const final;
  size_t clampedCount() const final { return clamped_; }
  const std::string& name() const final { return path_; }

  // Skips the rows before options.first (the factory calls it once, after construction).
  void seekToFirst();

protected:
  // Opens `path` for reading; throws hs::Error naming it.
  FilePoseSource(const std::string& path, const HandProfile& profile,
                 const PoseFileOptions& options);

  // Appends up to max_rows complete rows to `out` (out.count grows with each). On a bad row
  // throws hs::Error, leaving `out` with the good rows read before it (so an earlier limit error
  // in the same chunk is reported first).
  virtual void readRows(PoseBatch& out, size_t max_rows) = 0;
  // Skips up to n rows without parsing them; returns how many there were.
  virtual size_t skipRows(size_t n) = 0;
  // Data rows in the whole file when known cheaply, else 0.
  virtual size_t rowsInFile() const = 0;

  std::FILE* file() const { return file_.get(); }
  const std::string& path() const { return path_; }
  const std::array<float, kNumDofs>& rest() const { return rest_; }

private:
  std::string path_;
  std::array<float, kNumDofs> rest_{};
  std::array<DofLimit, kNumDofs> limits_{};
  std::vector<CoupledLimit> coupled_;
  PoseFileOptions options_;
  FilePtr file_;
  size_t rows_read_ = 0, clamped_ = 0, skipped_ = 0;
  std::optional<std::string> error_; // sticky: every later next() throws it again
  bool error_out_of_range_ = false;  // ... as an OutOfRangeError
};

// Helpers shared by the two readers.
[[noreturn]] void throwCannotRead(const std::string& path, int err);
// fread that retries short reads; returns fewer than `size` bytes only at the end of the file.
size_t readSome(std::FILE* file, const std::string& path, void* data, size_t size);
// Drops rows from `count` on (a chunk cut short by a bad row).
void truncateBatch(PoseBatch& batch, size_t count);

// The two formats (file_pose_source.cpp's factory picks one by extension).
std::unique_ptr<FilePoseSource> makeCsvPoseSource(const std::string& path,
                                                  const HandProfile& profile,
                                                  const PoseFileOptions& options);
std::unique_ptr<FilePoseSource> makeNpyPoseSource(const std::string& path,
                                                  const HandProfile& profile,
                                                  const PoseFileOptions& options);

} // namespace hs
