// handsynth: the OpenCL evaluator (PoCL's CPU device): the Evaluator contract
// (host/eval/evaluator.h) with kernels built from kernels/hand_model.{h,cl}, embedded in the
// binary. Also the device list `handsynth devices` prints. In a build without OpenCL
// (HANDSYNTH_WITH_OPENCL=OFF) the list is empty and makeClEvaluator throws.
#pragma once

#include "host/eval/evaluator.h"

#include <memory>
#include <string>
#include <vector>

namespace hs {

struct ClDeviceInfo {
  int index;            // position in the flattened list (all platforms, in platform order)
  std::string platform; // platform name
  std::string name;     // device name
  std::string type;     // "CPU", "GPU", "accelerator", "other"
  unsigned compute_units;
  unsigned vector_width_float; // preferred float vector width
  unsigned native_width_float;
};

// Every OpenCL device of every platform; empty (not an error) when there is no platform, or in
// a process that inherited an OpenCL runtime through fork (host/eval/cl_fork.h).
std::vector<ClDeviceInfo> listClDevices();

// Device index `auto` takes: $HANDSYNTH_CL_DEVICE if set, else 0. Throws hs::Error naming the
// variable when it is not a non-negative integer.
int defaultClDevice();

class ClEvaluator : public Evaluator {
public:
  virtual const std::string& deviceName() const = 0;
  virtual double buildSeconds() const = 0; // wall time of clBuildProgram when it was made

protected:
  using Evaluator::Evaluator;
};

// Context, queue and program for device `device_index` (>= 0, see listClDevices), specialized
// for the topology's tessellation. `source_suffix` is appended to the program source
// (benchmarks pass a unique comment to force a cold, uncached build). Throws hs::Error with
// the reason (no platform, no such device, build failure with the build log; in a child
// forked after its parent started OpenCL, kClForkMessage, as do its evaluator's calls).
std::unique_ptr<ClEvaluator> makeClEvaluator(int device_index, SharedTopology topo,
                                             const std::string& source_suffix = "");

} // namespace hs
