// handsynth: the evaluators: pose vectors -> skeleton + control nets -> surface samples on the
// fixed grid. One interface, one contract, three siblings (in the manner of OpenSubdiv's
// CpuEvaluator / TbbEvaluator / CLEvaluator): serial, oneTBB (host/eval/cpu_evaluators.cpp) and
// OpenCL on PoCL (host/eval/cl_evaluator.cpp), all running kernels/hand_model.h. One factory
// picks one from the back-end choice (host/eval/evaluator_factory.h). Flat arrays in, flat arrays
// out (host/model/layout.h).
#pragma once

#include "host/model/layout.h"
#include "host/model/topology.h"
#include "kernels/hand_model.h"

#include <cstddef>
#include <memory>
#include <string>
#include <utility>

namespace hs {

// The rig of each pose of a call: one for every pose (stride 0, converted from a rig) or one per
// pose (stride 1: shaped hands, host/model/shape.h).
struct RigSpan {
  const HsRig* first;
  size_t stride;
  RigSpan(const HsRig& one) : first(&one), stride(0) {} // NOLINT: implicit, one rig for all
  RigSpan(const HsRig* per_pose, size_t stride_) : first(per_pose), stride(stride_) {}
  const HsRig& operator[](size_t pose) const { return first[pose * stride]; }
};

// Not thread-safe: one caller at a time per evaluator (the OpenCL one sets kernel arguments
// and caches the rig per call); the parallelism is inside each call.
class Evaluator {
public:
  virtual ~Evaluator() = default;

  // Skeleton + control nets for `count` poses (MODEL sections 2-7).
  //   ctrl:   count x kCtrlFloatsPerPose (layout in host/model/layout.h)
  //   joints: count x kJointFloatsPerPose (21 joints x, y, z in mm), may be null
  //   rigs:   pose i's rig is rigs[i]
  //   dofs:   count x kDofFloatsPerPose, kernel units (radians, mm), canonical order
  virtual void controlNets(float* ctrl, float* joints, RigSpan rigs, const float* dofs,
                           size_t count) = 0;
  // Surface samples for `count` poses on the grid of topology() (vertex order in
  // host/model/topology.h). positions, normals: count x topology().vertex_count x 3 floats (mm;
  // unit vectors). ctrl as filled by controlNets.
  virtual void surfaces(float* positions, float* normals, const float* ctrl, size_t count) = 0;

  // "serial", "tbb", or "opencl (<device name>)".
  virtual std::string name() const = 0;
  const Topology& topology() const { return *topo_; }
  const SharedTopology& sharedTopology() const { return topo_; }

protected:
  explicit Evaluator(SharedTopology topo) : topo_(std::move(topo)) {}

private:
  SharedTopology topo_; // never null
};

// The serial and oneTBB evaluators (results do not depend on the partition: both give the
// same bits).
std::unique_ptr<Evaluator> makeSerialEvaluator(SharedTopology topo);
std::unique_ptr<Evaluator> makeTbbEvaluator(SharedTopology topo);

// One pose, one patch, every grid row: the unit of work of the serial and oneTBB loops.
//   positions, normals: (T+1)^2 x 3 floats; patch_ctrl: kCtrlFloatsPerPatch floats (the net of
//   slot topo.patches[patch].slot); patch: index into topo.patches
void evaluatePatch(float* positions, float* normals, const Topology& topo, const float* patch_ctrl,
                   int patch);

} // namespace hs
