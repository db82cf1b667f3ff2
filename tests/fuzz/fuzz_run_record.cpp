// libFuzzer target: what --resume and merge read back (host/job/run_dir.h): a manifest's
// complete records (inspectPriorRun) and run records (recordDifference). The input is split at
// its first NUL byte: manifest text, then a run record.
#include "host/job/run_dir.h"
#include "tests/fuzz/fuzz_support.h"

#include <filesystem>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string dir = [] {
    const std::string d = "/tmp/handsynth_fuzz_run_" + std::to_string(long(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  const std::string text(reinterpret_cast<const char*>(data), size);
  const size_t nul = text.find('\0');
  const std::string manifest = text.substr(0, nul);
  const std::string record = nul == std::string::npos ? std::string("{}") : text.substr(nul + 1);
  std::FILE* f = std::fopen((dir + "/manifest.jsonl").c_str(), "wb");
  std::fwrite(manifest.data(), 1, manifest.size(), f);
  std::fclose(f);
  f = std::fopen((dir + "/run.json").c_str(), "wb");
  std::fwrite(record.data(), 1, record.size(), f);
  std::fclose(f);
  hs_fuzz::expectOnlyHsErrors([&] {
    const hs::PriorRun prior = hs::inspectPriorRun(dir, hs::RunNames(), 0);
    if (prior.complete_bytes > manifest.size()) std::abort();
    (void)hs::recordDifference(prior.record_text, manifest);
    (void)hs::recordDifference(record, record);
  });
  return 0;
}
