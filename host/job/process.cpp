#include "host/job/process.h"

#include <ImfThreading.h>
#include <tbb/global_control.h>

#include <cstdlib>
#include <malloc.h>
#include <string>

namespace hs {

ProcessSettings::ProcessSettings(int threads) {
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
