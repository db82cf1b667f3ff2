#include "host/job/interrupt.h"

#include <atomic>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstring>
#include <stdexcept>
#include <unistd.h>

namespace hs {

namespace {

// Written by the handler and read by the pipeline's worker threads: a lock-free atomic, which
// is both async-signal-safe and race-free across threads (a volatile sig_atomic_t is only the
// former; ThreadSanitizer reported the read from a oneTBB worker).
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free atomic");

// One bit per stop signal that has arrived once: the next of its kind ends the process.
std::atomic<unsigned> g_seen{0};
static_assert(std::atomic<unsigned>::is_always_lock_free, "read and written by the handler");

// The files UnlinkOnSecondSignal names. A slot is armed only once its path is complete.
enum SlotState : int { kFree, kClaimed, kArmed };
constexpr int kSlots = 16;
struct Slot {
  std::atomic<int> state{kFree};
  char path[PATH_MAX];
};
Slot g_slots[kSlots];

extern "C" void onStopSignal(int sig) {
  const unsigned bit = 1u << unsigned(sig);
  if ((g_seen.fetch_or(bit, std::memory_order_relaxed) & bit) == 0) {
    g_signal.store(sig, std::memory_order_relaxed); // the first: ask the run to stop
    return;
  }
  // The second of its kind: remove the temporaries (no destructor runs after this), then the
  // default action. raise() leaves the signal pending (it is blocked while its handler runs),
  // so the process ends as this handler returns. Only async-signal-safe calls here.
  const int saved_errno = errno;
  for (Slot& slot : g_slots)
    if (slot.state.load(std::memory_order_acquire) == kArmed) ::unlink(slot.path);
  struct sigaction dfl = {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  sigaction(sig, &dfl, nullptr);
  raise(sig);
  errno = saved_errno;
}

} // namespace

void installInterruptHandlers() {
  static std::atomic<bool> installed{false};
  if (installed.exchange(true)) return;
  std::signal(SIGPIPE, SIG_IGN);
  struct sigaction sa = {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  // SA_RESTART: a read or write under way is not cut short by the first. (Not SA_RESETHAND:
  // the handler itself gives a second signal the default action, after the temporaries.)
  sa.sa_flags = SA_RESTART;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &sa, nullptr);
}

int interruptSignal() {
  return g_signal.load(std::memory_order_relaxed);
}

void requestInterrupt(int signal) {
  g_signal.store(signal, std::memory_order_relaxed);
}

UnlinkOnSecondSignal::UnlinkOnSecondSignal(const std::string& path) {
  if (path.size() >= PATH_MAX)
    throw Error(path.substr(0, 64) + "...: path longer than " + std::to_string(PATH_MAX - 1));
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (!g_slots[i].state.compare_exchange_strong(expected, kClaimed)) continue;
    std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
    g_slots[i].state.store(kArmed, std::memory_order_release);
    slot_ = i;
    return;
  }
  throw std::length_error("UnlinkOnSecondSignal: more than 16 files at once");
}

UnlinkOnSecondSignal::~UnlinkOnSecondSignal() {
  if (slot_ >= 0) g_slots[slot_].state.store(kFree, std::memory_order_release);
}

std::string signalName(int signal) {
  switch (signal) {
  case SIGINT:
    return "SIGINT";
  case SIGTERM:
    return "SIGTERM";
  case SIGHUP:
    return "SIGHUP";
  default:
    return "signal " + std::to_string(signal);
  }
}

} // namespace hs
