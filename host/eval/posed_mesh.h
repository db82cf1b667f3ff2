// handsynth: pose vectors -> posed meshes, the product functions every caller uses (the
// pipeline for a chunk, tests and benchmarks for one pose), so none rebuilds the chain.
#pragma once

#include "host/eval/evaluator.h"
#include "host/model/mesh.h"
#include "host/model/profile.h"
#include "host/model/topology.h"

#include <cstddef>
#include <vector>

namespace hs {

// A batch of posed hands, flat arrays in the layouts of host/model/layout.h.
struct PosedBatch {
  size_t count = 0;
  std::vector<float> dofs;      // count x kDofFloatsPerPose, kernel units (radians, mm)
  std::vector<float> ctrl;      // count x kCtrlFloatsPerPose
  std::vector<float> joints;    // count x kJointFloatsPerPose, mm
  std::vector<float> positions; // count x V x 3, mm
  std::vector<float> normals;   // count x V x 3, unit

  const float* positionsOf(size_t i, const Topology& topo) const {
    return positions.data() + i * topo.vertex_count * 3;
  }
  const float* normalsOf(size_t i, const Topology& topo) const {
    return normals.data() + i * topo.vertex_count * 3;
  }
  const float* jointsOf(size_t i) const { return joints.data() + i * kJointFloatsPerPose; }
  const float* ctrlOf(size_t i) const { return ctrl.data() + i * kCtrlFloatsPerPose; }
  const float* dofsOf(size_t i) const { return dofs.data() + i * kDofFloatsPerPose; }
  MeshView mesh(size_t i, const Topology& topo) const {
    return {positionsOf(i, topo), normalsOf(i, topo),  topo.part_ids.data(),
            topo.vertex_count,    topo.indices.data(), topo.triangle_count};
  }
};

// Evaluates `count` poses (file units: degrees, mm; canonical order) with `evaluator` and
// `rigs` (one for all, or one per pose) into `out` (resized; capacity kept, so a reused batch
// allocates nothing once warm).
void evaluatePoses(PosedBatch& out, Evaluator& evaluator, RigSpan rigs,
                   const float* poses_file_units, size_t count);

// One pose (file units) -> control nets, joints and mesh, on the serial evaluator.
PosedBatch posedMesh(const HandProfile& profile, const Topology& topo,
                     const float* pose_file_units);
// The same for a given rig (a shaped hand, host/model/shape.h).
PosedBatch posedMesh(const HsRig& rig, const Topology& topo, const float* pose_file_units);

} // namespace hs
