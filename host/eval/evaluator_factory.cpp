// The evaluator factory: the one place that picks the back end.
#include "host/eval/evaluator_factory.h"

#include "host/eval/cl_evaluator.h"
#include "host/eval/cl_fork.h"
#include "host/util/error.h"
#include "host/util/names.h"

namespace hs {

const std::vector<std::string>& backendNames() {
  static const std::vector<std::string> names = {"auto", "opencl", "tbb", "serial"};
  return names;
}

Backend parseBackend(const std::string& name) {
  if (const int i = findName(backendNames(), name); i >= 0) return Backend(i);
  throw Error("unknown back end '" + name + "' (" + joinNames(backendNames()) + ")");
}

bool openClBuiltIn() {
#ifdef HANDSYNTH_WITH_OPENCL
  return true;
#else
  return false;
#endif
}

EvaluatorChoice makeEvaluator(Backend backend, const SharedTopology& topo, int cl_device) {
  EvaluatorChoice choice;
  if (backend == Backend::kSerial) {
    choice.evaluator = makeSerialEvaluator(topo);
    return choice;
  }
  if (backend == Backend::kTbb) {
    choice.evaluator = makeTbbEvaluator(topo);
    return choice;
  }
  // A child forked after its parent started OpenCL cannot use it (host/eval/cl_fork.h).
  if (openClInheritedThroughFork()) {
    if (backend == Backend::kOpenCl)
      throw Error(std::string("OpenCL back end requested but unusable: ") + kClForkMessage);
    choice.notice = "back end: oneTBB (OpenCL unusable: this process was forked after its "
                    "parent started OpenCL, which does not survive fork)";
    choice.evaluator = makeTbbEvaluator(topo);
    return choice;
  }
  try {
    std::unique_ptr<ClEvaluator> cl =
        makeClEvaluator(cl_device >= 0 ? cl_device : defaultClDevice(), topo);
    if (backend == Backend::kAuto) choice.notice = "back end: OpenCL on " + cl->deviceName();
    choice.evaluator = std::move(cl);
    choice.opencl = true;
  } catch (const Error& e) {
    if (backend == Backend::kOpenCl)
      throw Error(std::string("OpenCL back end requested but unusable: ") + e.what());
    std::string why = e.what();
    if (size_t nl = why.find('\n'); nl != std::string::npos) why = why.substr(0, nl) + " ...";
    choice.notice = "back end: oneTBB (OpenCL unavailable: " + why + ")";
    choice.evaluator = makeTbbEvaluator(topo);
  }
  return choice;
}

} // namespace hs
