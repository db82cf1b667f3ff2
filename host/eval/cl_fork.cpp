#include "host/eval/cl_fork.h"

#include <pthread.h>

#include <atomic>
#include <mutex>

namespace hs {

const char* const kClForkMessage =
    "OpenCL is unusable in this process: it was forked from a process that had already "
    "started OpenCL, and PoCL's runtime does not survive fork (its calls would wait forever); "
    "use the oneTBB back end (backend \"tbb\") in forked processes such as DataLoader "
    "workers, or start them with the spawn or forkserver method";

namespace {

// Set in the child of a fork that happened after this process started OpenCL (and kept by
// the child's own children: the flag is copied and the handler runs again).
std::atomic<bool> g_cl_inherited{false};

void markChildOfOpenClProcess() {
  g_cl_inherited.store(true, std::memory_order_relaxed);
}

} // namespace

bool openClInheritedThroughFork() {
  return g_cl_inherited.load(std::memory_order_relaxed);
}

void noteOpenClStarting() {
  static std::once_flag registered;
  std::call_once(registered, [] { pthread_atfork(nullptr, nullptr, markChildOfOpenClProcess); });
}

} // namespace hs
