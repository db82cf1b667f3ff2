// Benchmark entry point: the program's process-wide settings (host/job/process.h), as the CLI
// applies them, then Google Benchmark's main.
#include "host/job/process.h"

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  // HANDSYNTH_BENCH_THREADS=N caps oneTBB and PoCL as --threads N does (bench/report.py runs
  // the suite once per thread count); unset or 0: all cores.
  int threads = 0;
  if (const char* text = std::getenv("HANDSYNTH_BENCH_THREADS")) {
    threads = std::atoi(text);
    if (threads < 0 || threads > 1024) {
      std::fprintf(stderr, "HANDSYNTH_BENCH_THREADS=%s: not 0..1024\n", text);
      return 1;
    }
  }
  hs::ProcessSettings process(threads);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
