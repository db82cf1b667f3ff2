// The serial and oneTBB evaluators: the same per-pose and per-patch loops over
// kernels/hand_model.h, serially or under tbb::parallel_for.
#include "host/eval/evaluator.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace hs {

namespace {

void controlNetOne(float* ctrl, float* joints, const HsRig& rig, const float* dofs) {
  HsSkeleton sk;
  hs_skeleton(&rig, dofs, &sk);
  hs_control_net(&rig, &sk, ctrl);
  if (joints)
    for (int j = 0; j < HS_NUM_JOINTS; ++j) {
      joints[j * 3 + 0] = sk.joint[j].x;
      joints[j * 3 + 1] = sk.joint[j].y;
      joints[j * 3 + 2] = sk.joint[j].z;
    }
}

void controlNetRange(float* ctrl, float* joints, RigSpan rigs, const float* dofs, size_t first,
                     size_t last) {
  for (size_t i = first; i < last; ++i)
    controlNetOne(ctrl + i * kCtrlFloatsPerPose,
                  joints ? joints + i * kJointFloatsPerPose : nullptr, rigs[i],
                  dofs + i * kDofFloatsPerPose);
}

// Work items (pose, patch) in [first, last).
void surfaceRange(float* positions, float* normals, const Topology& topo, const float* ctrl,
                  size_t first, size_t last) {
  const size_t per_patch = size_t(topo.grid) * size_t(topo.grid);
  for (size_t item = first; item < last; ++item) {
    const size_t patches = topo.patches.size();
    const size_t pose = item / patches, patch = item % patches;
    const size_t vertex = pose * topo.vertex_count + patch * per_patch;
    evaluatePatch(positions + vertex * 3, normals + vertex * 3, topo,
                  ctrl + pose * kCtrlFloatsPerPose +
                      size_t(topo.patches[patch].slot) * kCtrlFloatsPerPatch,
                  int(patch));
  }
}

class SerialEvaluator final : public Evaluator {
public:
  explicit SerialEvaluator(SharedTopology topo) : Evaluator(std::move(topo)) {}
  void controlNets(float* ctrl, float* joints, RigSpan rigs, const float* dofs,
                   size_t count) override {
    controlNetRange(ctrl, joints, rigs, dofs, 0, count);
  }
  void surfaces(float* positions, float* normals, const float* ctrl, size_t count) override {
    surfaceRange(positions, normals, topology(), ctrl, 0, count * topology().patches.size());
  }
  std::string name() const override { return "serial"; }
};

class TbbEvaluator final : public Evaluator {
public:
  explicit TbbEvaluator(SharedTopology topo) : Evaluator(std::move(topo)) {}
  void controlNets(float* ctrl, float* joints, RigSpan rigs, const float* dofs,
                   size_t count) override {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 16),
                      [&](const tbb::blocked_range<size_t>& r) {
                        controlNetRange(ctrl, joints, rigs, dofs, r.begin(), r.end());
                      });
  }
  void surfaces(float* positions, float* normals, const float* ctrl, size_t count) override {
    // Work item = (pose, patch); results do not depend on the partition.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, count * topology().patches.size(), 8),
                      [&](const tbb::blocked_range<size_t>& r) {
                        surfaceRange(positions, normals, topology(), ctrl, r.begin(), r.end());
                      });
  }
  std::string name() const override { return "tbb"; }
};

} // namespace

void evaluatePatch(float* positions, float* normals, const Topology& topo, const float* patch_ctrl,
                   int patch) {
  const int g = topo.grid;
  const int collapse = topo.patches[size_t(patch)].collapse;
  for (int a = 0; a < g; ++a)
    hs_eval_patch_row(patch_ctrl, topo.tess, a, collapse, topo.basis.data(), topo.dbasis.data(),
                      positions + size_t(a) * g * 3, normals + size_t(a) * g * 3);
}

std::unique_ptr<Evaluator> makeSerialEvaluator(SharedTopology topo) {
  return std::make_unique<SerialEvaluator>(std::move(topo));
}

std::unique_ptr<Evaluator> makeTbbEvaluator(SharedTopology topo) {
  return std::make_unique<TbbEvaluator>(std::move(topo));
}

} // namespace hs
