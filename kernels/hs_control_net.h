/*
 * handsynth kernel module: all control nets of one pose, the chains' (hs_chain_nets.h) then the
 * palm sheet's (hs_palm_sheet.h). The OpenCL kernel hs_control_nets and the C++ evaluators call
 * hs_skeleton, then this.
 * Needs hs_layout.h, hs_rig.h, hs_skeleton.h, hs_chain_nets.h, hs_palm_sheet.h.
 */
#ifndef HANDSYNTH_KERNELS_HS_CONTROL_NET_H
#define HANDSYNTH_KERNELS_HS_CONTROL_NET_H

/* out: hs_patch_floats(HS_NUM_PATCHES) floats, the nets in slot order (hs_layout.h). */
HS_FN void hs_control_net(HS_RIG const HsRig* rig, const HS_PRIVATE HsSkeleton* sk,
                          HS_GLOBAL float* out) {
  int c, i;
  for (c = 0; c < HS_NUM_CHAINS; ++c) hs_chain_net(rig, sk, c, hs_patch(out, hs_chain_slot(c, 0)));
  if (rig->palm_rule == HS_PALM_SHEET) {
    hs_palm_sheet(rig, sk, out);
  } else {
    /* No palm sheet: its slots are not evaluated, but keep the buffer deterministic. */
    for (i = hs_patch_floats(HS_PALM_BACK); i < hs_patch_floats(HS_NUM_PATCHES); ++i) out[i] = 0.0f;
  }
}

#endif /* HANDSYNTH_KERNELS_HS_CONTROL_NET_H */
