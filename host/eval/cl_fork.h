// handsynth: OpenCL and fork(). PoCL's runtime (its device threads, its queues) belongs to the
// process that started it and does not survive fork(): in a child, the first enqueue or
// release waits forever for a device thread that stayed in the parent. The OpenCL layer calls
// noteOpenClStarting() before its first OpenCL call; from then on a pthread_atfork child
// handler marks every child (and its children) as having inherited the runtime. In such a
// child nothing calls OpenCL: makeClEvaluator and an inherited evaluator's calls throw
// hs::Error (kClForkMessage), makeEvaluator's auto takes oneTBB, and inherited handles are
// leaked on purpose, never released (host/eval/cl_handle.h).
#pragma once

namespace hs {

// True in a process forked (directly or not) from one that had started OpenCL.
bool openClInheritedThroughFork();

// Why OpenCL is refused there, and what to do instead (worded for any caller: no flag names).
extern const char* const kClForkMessage;

// Records that this process is about to start an OpenCL runtime. Idempotent, thread-safe.
void noteOpenClStarting();

} // namespace hs
