// The OpenCL evaluator's functions in a build without OpenCL (HANDSYNTH_WITH_OPENCL=OFF): no
// devices, and making one is an error that says why (the factory falls back or reports it).
#include "host/eval/cl_evaluator.h"
#include "host/util/error.h"

namespace hs {

std::vector<ClDeviceInfo> listClDevices() {
  return {};
}

int defaultClDevice() {
  return 0;
}

std::unique_ptr<ClEvaluator> makeClEvaluator(int, SharedTopology, const std::string&) {
  throw Error("OpenCL: this handsynth was built without OpenCL (HANDSYNTH_WITH_OPENCL=OFF)");
}

} // namespace hs
