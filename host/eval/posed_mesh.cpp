#include "host/eval/posed_mesh.h"

#include "host/model/dofs.h"

namespace hs {

void evaluatePoses(PosedBatch& out, Evaluator& evaluator, RigSpan rigs,
                   const float* poses_file_units, size_t count) {
  const Topology& topo = evaluator.topology();
  out.count = count;
  out.dofs.resize(count * kDofFloatsPerPose);
  out.ctrl.resize(count * kCtrlFloatsPerPose);
  out.joints.resize(count * kJointFloatsPerPose);
  out.positions.resize(count * topo.vertex_count * 3);
  out.normals.resize(out.positions.size());
  for (size_t i = 0; i < count; ++i)
    poseToKernelUnits(&out.dofs[i * kDofFloatsPerPose], poses_file_units + i * kNumDofs);
  evaluator.controlNets(out.ctrl.data(), out.joints.data(), rigs, out.dofs.data(), count);
  evaluator.surfaces(out.positions.data(), out.normals.data(), out.ctrl.data(), count);
}

PosedBatch posedMesh(const HandProfile& profile, const Topology& topo,
                     const float* pose_file_units) {
  return posedMesh(profile.rig, topo, pose_file_units);
}

PosedBatch posedMesh(const HsRig& rig, const Topology& topo, const float* pose_file_units) {
  std::unique_ptr<Evaluator> serial = makeSerialEvaluator(borrowTopology(topo)); // this call only
  PosedBatch out;
  evaluatePoses(out, *serial, rig, pose_file_units, 1);
  return out;
}

} // namespace hs
