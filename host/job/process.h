// handsynth: process-wide settings, applied once by the program (the CLI, the benchmark main)
// before any work, never inside a writer.
#pragma once

#include <tbb/global_control.h>

#include <memory>
#include <string>
#include <vector>

namespace hs {

// Holds the settings for its lifetime (the oneTBB cap is scoped).
class ProcessSettings {
public:
  // threads: cap for oneTBB and PoCL (0: all cores). Sets, once per process:
  // - OpenEXR's global thread pool to 0: files are written in parallel under oneTBB, and
  //   OpenEXR's own pool would only add hand-offs per chunk (measured fastest, README);
  // - on glibc, malloc's mmap/trim thresholds: zlib and PIZ allocate ~0.3-1 MB of state per
  //   EXR chunk, and with glibc's defaults every chunk pays fresh page faults (bench_exr
  //   measured PIZ 5x slower serially, zip/PIZ 4-7x slower with 64 files in parallel); freed
  //   memory stays in the process instead (at most 32 MB of free heap top per arena);
  // - POCL_MAX_PTHREAD_COUNT = threads when threads > 0 (PoCL reads it when its platform is
  //   first opened, so this must come before any OpenCL call); before that, inherited
  //   POCL_MAX_PTHREAD_COUNT / POCL_CPU_MAX_CU_COUNT values that are not thread counts are
  //   removed (notices()).
  explicit ProcessSettings(int threads);
  ~ProcessSettings();
  ProcessSettings(const ProcessSettings&) = delete;
  ProcessSettings& operator=(const ProcessSettings&) = delete;
  // What was changed in the inherited environment (PoCL settings that are not valid thread
  // counts are removed before PoCL reads them), for the log.
  const std::vector<std::string>& notices() const { return notices_; }

private:
  std::unique_ptr<tbb::global_control> cap_;
  std::vector<std::string> notices_;
};

} // namespace hs
