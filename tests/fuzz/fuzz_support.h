// Shared by the libFuzzer targets (tests/fuzz/*.cpp): the input as a file (the
// readers take paths, as the program does), and the one outcome besides success a reader may
// have: hs::Error. Anything else (another exception, a crash, a sanitizer report, a hang) is a
// finding.
#pragma once

#include "host/model/profile.h"
#include "host/poses/pose_source.h"
#include "host/util/error.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>

namespace hs_fuzz {

// A per-process file for the input (fuzzers run one input at a time per process).
inline std::string writeInput(const uint8_t* data, size_t size, const char* suffix) {
  static const std::string dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    return std::string(tmp && *tmp ? tmp : "/tmp");
  }();
  const std::string path = dir + "/handsynth_fuzz_" + std::to_string(long(::getpid())) + suffix;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

template <class Fn> void expectOnlyHsErrors(Fn&& fn) {
  try {
    fn();
  } catch (const hs::Error&) {
    // bad input, reported: fine
  }
}

// A pose file of the given suffix (".csv" or ".npy") read chunk by chunk to its end, with and
// without clamping.
inline void readPoseFile(const uint8_t* data, size_t size, const char* suffix) {
  static const hs::HandProfile profile = hs::loadProfile("default");
  const std::string path = writeInput(data, size, suffix);
  for (bool clamp : {false, true}) {
    expectOnlyHsErrors([&] {
      hs::PoseFileOptions o;
      o.clamp = clamp;
      auto source = hs::openPoseFile(path, profile, o);
      hs::PoseBatch batch;
      for (int chunks = 0; chunks < 10000; ++chunks) {
        source->next(batch, 7);
        if (batch.count == 0) break;
      }
    });
  }
}

} // namespace hs_fuzz
