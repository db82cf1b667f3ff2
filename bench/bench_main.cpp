// Benchmark entry point: the program's process-wide settings (host/job/process.h), as the CLI
// applies them, then Google Benchmark's main.
#include "host/job/process.h"

#include <benchmark/benchmark.h>

int main(int argc, char** argv) {
  hs::ProcessSettings process(0);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
