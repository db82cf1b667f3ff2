#include "host/pose_io.h"

#include "host/pose_stream.h"

#include <cstdint>
#include <limits>

namespace hs {

// The parsers (and applyLimits) live in host/pose_stream.cpp: a whole-file read is a PoseStream
// read to the end, so both give the same values, ids and error messages.
PoseBatch readPoses(const std::string& path, const HandProfile& profile) {
  // readPoses does not check limits (applyLimits does, separately): let every value through.
  HandProfile unlimited = profile;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  for (DofLimit& limit : unlimited.limits) limit = {-kInf, kInf};
  PoseStream stream(path, unlimited, false);
  PoseBatch batch;
  stream.next(batch, SIZE_MAX); // the whole file as one chunk
  return batch;
}

} // namespace hs
