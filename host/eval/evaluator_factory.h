// handsynth: the one place that picks the back end: a name -> Backend, Backend -> Evaluator.
// Above both the interface (host/eval/evaluator.h) and the OpenCL evaluator
// (host/eval/cl_evaluator.h), so neither includes the other's side.
#pragma once

#include "host/eval/evaluator.h"

#include <memory>
#include <string>
#include <vector>

namespace hs {

enum class Backend { kAuto, kOpenCl, kTbb, kSerial };
// "auto" | "opencl" | "tbb" | "serial" (backendNames(), in enum order); throws hs::Error naming
// the value and listing them otherwise.
const std::vector<std::string>& backendNames();
Backend parseBackend(const std::string& name);
// True when this build has the OpenCL evaluator (HANDSYNTH_WITH_OPENCL).
bool openClBuiltIn();

struct EvaluatorChoice {
  std::unique_ptr<Evaluator> evaluator;
  std::string notice;  // for auto: which back end and why (one line, no newline), else ""
  bool opencl = false; // the evaluator is the OpenCL one
};

// The one place that picks the back end. kAuto: OpenCL when this build has it, a device is
// found and the program builds, else oneTBB, with a notice saying which and why. kOpenCl: any
// failure is an hs::Error saying why. kTbb / kSerial never touch OpenCL. In a process that
// inherited an OpenCL runtime through fork (host/eval/cl_fork.h), kAuto takes oneTBB
// with a notice saying so and kOpenCl is an error naming the fix. cl_device: a device
// index of listClDevices (host/eval/cl_evaluator.h), or -1 for defaultClDevice().
EvaluatorChoice makeEvaluator(Backend backend, const SharedTopology& topo, int cl_device = -1);

} // namespace hs
