// handsynth: stopping a run cleanly on a signal (issue 11). SIGINT, SIGTERM and SIGHUP ask the
// run to stop: the pipeline stops reading, finishes the chunks in flight (their files complete
// and listed), the sinks close their streamed files, and the job ends with Interrupted
// (the CLI exits 128 + signal). A second signal of the same kind ends the process at once
// (the default action). SIGPIPE is ignored: a log written into a closed pipe loses the lines,
// never the run.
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

// Thrown by a job that stopped on a signal after finishing cleanly; what() is the summary.
class Interrupted : public Error {
public:
  Interrupted(int signal, const std::string& what) : Error(what), signal_(signal) {}
  int signal() const { return signal_; }

private:
  int signal_;
};

} // namespace hs
