// handsynth: incremental pose reading for the streaming pipeline (never the whole file at once).
#pragma once

#include "host/pose_io.h"
#include "host/profile.h"

#include <cstddef>
#include <memory>
#include <string>

namespace hs {

// Reads a .csv (line by line) or .npy (chunked reads) pose file a chunk at a time, with the same
// rules and error messages as readPoses (host/pose_io.h), and applies the profile's limits
// (error, or clamp when `clamp`) as it goes. Memory is bounded by the chunk, not the file.
class PoseStream {
public:
  // Opens the file and reads the header; throws hs::Error (file, reason) on failure.
  PoseStream(const std::string& path, const HandProfile& profile, bool clamp);
  ~PoseStream();
  PoseStream(const PoseStream&) = delete;
  PoseStream& operator=(const PoseStream&) = delete;

  // Fills `out` with up to max_poses poses (out.count == 0 at the end of the file). Throws
  // hs::Error naming the file, the 1-based row and the column on the first bad row: the chunks
  // before it were returned by earlier calls; the call whose chunk holds the bad row throws and
  // returns nothing (so a chunk is processed whole or not at all), and so do later calls.
  void next(PoseBatch& out, size_t max_poses);

  size_t rowsRead() const;     // data rows returned so far
  size_t clampedCount() const; // values clamped so far
  // Total data rows when known up front (.npy: from the shape), else 0 (.csv).
  size_t knownTotal() const;
  const std::string& path() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace hs
