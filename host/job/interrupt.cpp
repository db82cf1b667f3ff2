#include "host/job/interrupt.h"

#include <atomic>
#include <csignal>

namespace hs {

namespace {

// Written by the handler and read by the pipeline's worker threads: a lock-free atomic, which
// is both async-signal-safe and race-free across threads (a volatile sig_atomic_t is only the
// former; ThreadSanitizer reported the read from a oneTBB worker).
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free atomic");

extern "C" void onStopSignal(int sig) {
  g_signal.store(sig, std::memory_order_relaxed);
}

} // namespace

void installInterruptHandlers() {
  static std::atomic<bool> installed{false};
  if (installed.exchange(true)) return;
  std::signal(SIGPIPE, SIG_IGN);
  struct sigaction sa = {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  // SA_RESETHAND: a second signal takes the default action (ends the process); SA_RESTART: a
  // read or write under way is not cut short by the first.
  sa.sa_flags = SA_RESETHAND | SA_RESTART;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &sa, nullptr);
}

int interruptSignal() {
  return g_signal.load(std::memory_order_relaxed);
}

void requestInterrupt(int signal) {
  g_signal.store(signal, std::memory_order_relaxed);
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
