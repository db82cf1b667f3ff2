/*
 * handsynth OpenCL kernels (PoCL CPU device). The host prepends, in this order:
 *   #define HS_TESS <T>         quads per patch side (fixed per run)
 *   #define HS_EVAL_PATCHES <P> patches evaluated per pose (the topology's, per palm rule)
 *   the kernel modules kernels/hs_*.h, concatenated in the order of HANDSYNTH_KERNEL_FILES
 *   (CMakeLists.txt; the same math the oneTBB path compiles through kernels/hand_model.h)
 * and embeds the whole source in the binary at build time.
 */
#pragma OPENCL FP_CONTRACT OFF

#define HS_GRID (HS_TESS + 1)
#define HS_PATCH_VERTS (HS_GRID * HS_GRID)

/* One work-item per pose: skeleton + all HS_NUM_PATCHES control nets (MODEL sections 2-7).
 * rigs: pose i's rig is rigs[i * rig_stride] (stride 0: one rig for all, 1: one per pose, a
 * shaped hand each); dofs: count x HS_NUM_DOFS (radians, mm); ctrl: count x HS_NUM_PATCHES x
 * 16 x 4; joints: count x 21 x 3. */
__kernel void hs_control_nets(__global const HsRig* rigs, int rig_stride,
                              __global const float* dofs, __global float* ctrl,
                              __global float* joints, int count) {
  int pose = get_global_id(0);
  if (pose >= count) return;
  __global const HsRig* rig = rigs + (size_t)pose * (size_t)rig_stride;
  float dof[HS_NUM_DOFS];
  for (int i = 0; i < HS_NUM_DOFS; ++i) dof[i] = dofs[pose * HS_NUM_DOFS + i];
  HsSkeleton sk;
  hs_skeleton(rig, dof, &sk);
  hs_control_net(rig, &sk, ctrl + (size_t)pose * HS_NUM_PATCHES * HS_FLOATS_PER_PATCH);
  for (int j = 0; j < HS_NUM_JOINTS; ++j) {
    __global float* q = joints + ((size_t)pose * HS_NUM_JOINTS + j) * 3;
    q[0] = sk.joint[j].x;
    q[1] = sk.joint[j].y;
    q[2] = sk.joint[j].z;
  }
}

/* One work-item per (pose, evaluated patch, grid row): the row's v-contraction is done once and
 * reused for the T+1 samples along u (hs_eval_patch_row). Global size: count * P * (T+1).
 * basis/dbasis: (T+1) x 4 Bernstein tables, built once per run on the host; slots: the
 * control-net slot of each evaluated patch (host/model/topology.h). */
__kernel void hs_surfaces(__global const float* ctrl, __constant float* basis,
                          __constant float* dbasis, __global float* pos, __global float* nrm,
                          __constant int* slots, int count) {
  size_t gid = get_global_id(0);
  size_t row = gid % HS_GRID, item = gid / HS_GRID;
  size_t patch = item % HS_EVAL_PATCHES, pose = item / HS_EVAL_PATCHES;
  if (pose >= (size_t)count) return;
  int slot = slots[patch];
  size_t vertex = (pose * HS_EVAL_PATCHES + patch) * HS_PATCH_VERTS + row * HS_GRID;
  hs_eval_patch_row(ctrl + (pose * HS_NUM_PATCHES + (size_t)slot) * HS_FLOATS_PER_PATCH, HS_TESS,
                    (int)row, hs_patch_collapse(slot), basis, dbasis, pos + vertex * 3,
                    nrm + vertex * 3);
}
