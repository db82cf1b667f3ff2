// handsynth: stopping a run cleanly on a signal. SIGINT, SIGTERM and SIGHUP ask the
// run to stop: the pipeline stops reading, finishes the chunks in flight (their files complete
// and listed), the sinks close their streamed files, and the job ends with Interrupted
// (the CLI exits 128 + signal). A second signal of the same kind ends the process at once
// (the default action), after removing the files an UnlinkOnSecondSignal names. SIGPIPE is
// ignored: a log written into a closed pipe loses the lines, never the run.
#pragma once

#include "host/util/error.h"

#include <string>

namespace hs {

// Installs the handlers (once per process; the CLI calls it before any work).
void installInterruptHandlers();

// The signal that asked the run to stop, or 0. Async-signal-safe to set, cheap to read.
int interruptSignal();

// For tests: as if `signal` had arrived (0 clears).
void requestInterrupt(int signal);

// "SIGINT", "SIGTERM", "SIGHUP", else "signal N".
std::string signalName(int signal);

// While alive, `path` (a temporary this process created) is removed if a second signal ends
// the process: the default action runs no destructor, so the handler unlinks it just before.
// Registration and removal are async-signal-safe to race with the handler (a path seen by the
// handler is at worst one already renamed away: unlink fails, harmlessly). At most 16 at once
// per process; a path longer than PATH_MAX - 1 is an error (hs::Error naming it).
class UnlinkOnSecondSignal {
public:
  explicit UnlinkOnSecondSignal(const std::string& path);
  ~UnlinkOnSecondSignal();
  UnlinkOnSecondSignal(const UnlinkOnSecondSignal&) = delete;
  UnlinkOnSecondSignal& operator=(const UnlinkOnSecondSignal&) = delete;

private:
  int slot_ = -1;
};

// Thrown by a job that stopped on a signal after finishing cleanly; what() is the summary.
class Interrupted : public Error {
public:
  Interrupted(int signal, const std::string& what) : Error(what), signal_(signal) {}
  int signal() const { return signal_; }

private:
  int signal_;
};

} // namespace hs
