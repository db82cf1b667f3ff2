// handsynth: the `generate` job, a driver over four steps: describe (a RunSpec,
// host/job/run_spec.h), assemble (its parts: host/job/assembly.h), claim the directory
// (host/job/run_dir.h RunDirectory), run (the pipeline: host/job/pipeline.h), report.
#pragma once

#include "host/job/run_spec.h"

#include <cstdio>
#include <string>

namespace hs {

struct GenerateReport {
  size_t poses = 0, files = 0, clamped = 0;
  size_t resumed = 0; // poses an earlier run had completed (--resume), not made again
  size_t rejected_draws = 0, unresolved = 0; // sampling: draws over the penetration threshold
  unsigned long long bytes = 0;
  double seconds = 0;
  std::string backend; // the evaluator's name: "opencl (<device>)", "tbb", "serial"
  // Wall time summed per stage (they overlap, so shares are of the summed total).
  double read_s = 0, compute_s = 0, write_s = 0, record_s = 0;
};

// Runs the job. The options, profile, cameras, back end and first chunk of poses are checked
// before anything is written; then the output directory is locked for the run and checked for
// another run's outputs (refused unless resume or overwrite); a bad row later stops the run after
// every chunk before it is complete and listed in the manifest, and then throws. Throws hs::Error
// (bad input, unwritable output) naming the file, row and column. `log` (may be null) receives the
// back-end notice, progress and the clamp count unless quiet.
// A signal (host/job/interrupt.h) stops it after the chunks in flight, with hs::Interrupted.
GenerateReport runGenerate(const RunSpec& spec, std::FILE* log);

} // namespace hs
