// handsynth: the OpenCL back end (PoCL's CPU device): the same two stages as host/backend_tbb,
// same flat inputs and outputs, kernels built from kernels/hand_model.{h,cl} embedded in the
// binary.
#pragma once

#include "host/topology.h"
#include "kernels/hand_model.h"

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

// Every OpenCL device of every platform; empty (not an error) when there is no platform.
std::vector<ClDeviceInfo> listClDevices();

// Device index `auto` takes: $HANDSYNTH_CL_DEVICE if set, else 0.
int defaultClDevice();

class ClBackend {
public:
  // Context, queue and program for device `device_index` (see listClDevices), specialized for
  // the topology's tessellation. Throws hs::Error with the reason (no platform, no such
  // device, build failure with the build log).
  ClBackend(int device_index, const Topology& topo) : ClBackend(device_index, topo, "") {}
  // As above, with `source_suffix` appended to the program source (benchmarks use a unique
  // comment to force a cold, uncached build).
  ClBackend(int device_index, const Topology& topo, const std::string& source_suffix);
  ~ClBackend();
  ClBackend(const ClBackend&) = delete;
  ClBackend& operator=(const ClBackend&) = delete;

  // Same contracts as controlNetsTbb / surfacesTbb (host/backend_tbb.h).
  void controlNets(float* ctrl, float* joints, const HsRig& rig, const float* dofs, size_t count);
  void surfaces(float* positions, float* normals, const float* ctrl, size_t count);

  const std::string& deviceName() const;
  double buildSeconds() const; // wall time of clBuildProgram in the constructor

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace hs
