#include "host/job/process.h"

#include <ImfThreading.h>
#include <tbb/global_control.h>

#include <cstdlib>
#include <malloc.h>
#include <string>
#include <vector>

namespace hs {

namespace {

// PoCL reads these when its platform first opens and crashes on some malformed values (a
// segfault on POCL_MAX_PTHREAD_COUNT=abc): a value that is not a whole number in
// 1..4096 is removed from the environment before any OpenCL call, with a notice.
void sanitizePoclEnvironment(std::vector<std::string>& notices) {
  for (const char* name : {"POCL_MAX_PTHREAD_COUNT", "POCL_CPU_MAX_CU_COUNT"}) {
    const char* value = std::getenv(name);
    if (!value) continue;
    const std::string text = value;
    bool ok = !text.empty() && text.size() <= 4;
    for (char c : text) ok &= c >= '0' && c <= '9';
    if (ok) ok = std::stoi(text) >= 1 && std::stoi(text) <= 4096;
    if (ok) continue;
    notices.push_back(std::string(name) + "='" + text +
                      "' is not a thread count in 1..4096: ignored (unset for PoCL)");
    unsetenv(name);
  }
}

} // namespace

ProcessSettings::ProcessSettings(int threads) {
  sanitizePoclEnvironment(notices_);
  Imf::setGlobalThreadCount(0);
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, 4 << 20);
  mallopt(M_TRIM_THRESHOLD, 32 << 20);
#endif
  if (threads > 0) {
    setenv("POCL_MAX_PTHREAD_COUNT", std::to_string(threads).c_str(), 1);
    cap_ = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                 size_t(threads));
  }
}

ProcessSettings::~ProcessSettings() = default;

} // namespace hs
