/*
 * handsynth kernel module: the fixed layout. Counts of chains, bones, joints and DOFs, the
 * control-net slots of one pose, where a control point lives in a patch, and the named slot
 * helpers that every later module uses instead of raw offsets. Host code (host/model/layout.h,
 * host/model/topology.cpp) builds its tables from the same constants.
 * Needs hs_platform.h, hs_vec.h.
 */
#ifndef HANDSYNTH_KERNELS_HS_LAYOUT_H
#define HANDSYNTH_KERNELS_HS_LAYOUT_H

/* ---- Chains, bones, joints, DOFs ----------------------------------------------------- */

/* Chains in joint order (MediaPipe/FreiHAND): 0 thumb, 1 index, 2 middle, 3 ring, 4 little. */
#define HS_NUM_CHAINS 5
#define HS_CHAIN_THUMB 0
/* The fingers k = 0 (index) .. 3 (little), in the palm sheet's column order. */
#define HS_NUM_FINGERS (HS_NUM_CHAINS - 1)
/* Each chain: bone 0 is fixed to the hand (carpal base -> thumb CMC / finger MCP, our palm),
 * bones 1..3 move (thumb: metacarpal, proximal, distal; finger: proximal, middle, distal). */
#define HS_BONES_PER_CHAIN 4
#define HS_NUM_BONES (HS_NUM_CHAINS * HS_BONES_PER_CHAIN)
/* The distal bone, whose end carries the fingertip dome. */
#define HS_TIP_BONE (HS_BONES_PER_CHAIN - 1)
/* The wrist point 0, then one joint at the far end of each chain's bones. */
#define HS_NUM_JOINTS (1 + HS_NUM_BONES)
/* Canonical DOF vector: index, middle, ring, little (mcp_flex, mcp_abd, pip_flex, dip_flex),
 * thumb (cmc_flex, cmc_abd, mcp_flex, ip_flex), rot_x, rot_y, rot_z, tx, ty, tz. */
#define HS_NUM_DOFS 26
#define HS_DOFS_PER_CHAIN 4
#define HS_DOF_ROT_X 20
#define HS_DOF_T_X 23

/* Chain c of finger k (the thumb is chain 0). */
HS_FN int hs_finger_chain(int k) {
  return k + 1;
}
/* Bone b of chain c in HsSkeleton.bone. */
HS_FN int hs_bone_index(int c, int b) {
  return c * HS_BONES_PER_CHAIN + b;
}
/* First DOF of chain c in the canonical vector (thumb last in the file order). */
HS_FN int hs_chain_dof(int c) {
  return c == HS_CHAIN_THUMB ? HS_NUM_FINGERS * HS_DOFS_PER_CHAIN : HS_DOFS_PER_CHAIN * (c - 1);
}
/* Joint index of the chain's first movable joint (thumb CMC = 1, index MCP = 5, ...): the end
 * of its fixed bone 0. */
HS_FN int hs_chain_root_joint(int c) {
  return 1 + hs_bone_index(c, 0);
}

/* ---- Control-net slots of one pose ---------------------------------------------------- */

/* Patches per chain: upper + bottom for each of the 4 bones, then tip cap (upper, bottom),
 * then wrist cap (upper, bottom). These are slots relative to the chain's first
 * (hs_chain_slot); hs_upper_patch and hs_bottom_patch give a bone's. */
#define HS_PATCHES_PER_CHAIN 12
#define HS_PATCH_TIP_CAP 8
#define HS_PATCH_WRIST_CAP 10
/* After the chains' slots, the palm sheet's (ours; HsRig.palm_rule = HS_PALM_SHEET, see
 * hs_palm_sheet): two rows of 4 dorsal and 4 palmar columns (index .. little), the thumb's
 * collar (two halves, upper and bottom each), 8 forearm patches and 8 end-dome patches (the
 * proximal palm row, forearm and dome are rigid in the hand frame). Every slot has a control
 * net; which slots are evaluated depends on the palm rule (host/model/topology). */
#define HS_PALM_BACK (HS_NUM_CHAINS * HS_PATCHES_PER_CHAIN) /* distal palm row, dorsal */
#define HS_PALM_FRONT (HS_PALM_BACK + HS_NUM_FINGERS)       /* distal palm row, palmar */
#define HS_COLLAR (HS_PALM_FRONT + HS_NUM_FINGERS)          /* 2 halves x (upper, bottom) */
#define HS_PALM_PROX_BACK (HS_COLLAR + 4)                   /* proximal palm row (rigid), dorsal */
#define HS_PALM_PROX_FRONT (HS_PALM_PROX_BACK + HS_NUM_FINGERS)
#define HS_FOREARM (HS_PALM_PROX_FRONT + HS_NUM_FINGERS)
#define HS_PALM_DOME (HS_FOREARM + 8)
#define HS_NUM_RIGID 24 /* proximal palm row, forearm, dome: from HS_PALM_PROX_BACK on */
/* The thumb's proximal, distal and tip patches are cut at u = 1/2 in the palm sheet (the collar
 * meets the thumb's MCP ring in two halves): the first halves stay in the chain's slots
 * (hs_thumb_cut), the second halves go here, in the same order (hs_thumb_half). */
#define HS_THUMB_HALVES (HS_PALM_PROX_BACK + HS_NUM_RIGID)
#define HS_NUM_THUMB_CUTS 6 /* proximal, distal, tip cap: upper and bottom each */
#define HS_NUM_PATCHES (HS_THUMB_HALVES + HS_NUM_THUMB_CUTS)

/* Chain c's slot s (s relative to the chain: hs_upper_patch, HS_PATCH_TIP_CAP, ...). */
HS_FN int hs_chain_slot(int c, int s) {
  return c * HS_PATCHES_PER_CHAIN + s;
}
/* Bone b's upper patch, relative to its chain (MODEL section 3: two patches per bone). */
HS_FN int hs_upper_patch(int b) {
  return 2 * b;
}
/* The bottom patch of an upper one (bones, caps, collar halves): always the next slot. */
HS_FN int hs_bottom_of(int upper) {
  return upper + 1;
}
/* Bone b's bottom patch (MODEL section 5), relative to its chain. */
HS_FN int hs_bottom_patch(int b) {
  return hs_bottom_of(hs_upper_patch(b));
}
/* The collar's upper patch of half h (0 proximal: from the proximal palm row's lens, 1 distal:
 * from the distal row's); its bottom patch is hs_bottom_of it. */
HS_FN int hs_collar_upper(int h) {
  return HS_COLLAR + 2 * h;
}
/* The m-th cut patch of the thumb (m < HS_NUM_THUMB_CUTS: its proximal bone's upper, bottom,
 * the distal's, the tip cap's), which keeps its first half, and the slot of its second half. */
HS_FN int hs_thumb_cut(int m) {
  return hs_chain_slot(HS_CHAIN_THUMB, hs_upper_patch(2) + m);
}
HS_FN int hs_thumb_half(int m) {
  return HS_THUMB_HALVES + m;
}

/* The slot whose patch a slot's patch is the second half of (the thumb's cut patches), or the
 * slot itself. */
HS_FN int hs_first_half_slot(int slot) {
  return slot >= HS_THUMB_HALVES ? hs_thumb_cut(slot - HS_THUMB_HALVES) : slot;
}

/* Which grid row of a patch collapses to a point (cap apex), from the patch index. */
#define HS_COLLAPSE_NONE 0
#define HS_COLLAPSE_V0 1
#define HS_COLLAPSE_V1 2

HS_FN int hs_patch_collapse(int patch) {
  int first = hs_first_half_slot(patch); /* halves collapse like their first halves */
  int slot = first % HS_PATCHES_PER_CHAIN;
  if (first >= HS_PALM_DOME) return HS_COLLAPSE_V1;
  if (first >= HS_PALM_BACK) return HS_COLLAPSE_NONE;
  if (slot == HS_PATCH_TIP_CAP || slot == HS_PATCH_WRIST_CAP) return HS_COLLAPSE_V1;
  if (slot == hs_bottom_of(HS_PATCH_TIP_CAP) || slot == hs_bottom_of(HS_PATCH_WRIST_CAP))
    return HS_COLLAPSE_V0;
  return HS_COLLAPSE_NONE;
}

/* ---- Control points in a patch -------------------------------------------------------- */

/* Bicubic: 4 x 4 control points (x, y, z, w) per patch. */
#define HS_CTRL_PER_PATCH 16
#define HS_FLOATS_PER_CTRL_POINT 4
#define HS_FLOATS_PER_PATCH (HS_CTRL_PER_PATCH * HS_FLOATS_PER_CTRL_POINT)

/* Control points are stored per patch as 16 x (x, y, z, w), point [i][j] at
 * hs_point_floats(i, j): i = 0..3 across (parameter u), j = 0..3 along (parameter v).
 * Cartesian, weight separate. */
HS_FN int hs_point_floats(int i, int j) {
  return (i * 4 + j) * HS_FLOATS_PER_CTRL_POINT;
}
/* Floats before slot p: a pose's nets are HS_NUM_PATCHES patches in slot order. */
HS_FN int hs_patch_floats(int p) {
  return p * HS_FLOATS_PER_PATCH;
}
/* The patch at slot p of the nets that start at net (a pose's, or a chain's with its relative
 * slots). */
HS_FN HS_GLOBAL float* hs_patch(HS_GLOBAL float* net, int p) {
  return net + hs_patch_floats(p);
}

HS_FN void hs_store_point(HS_GLOBAL float* patch, int i, int j, HsVec3 p, float w) {
  HS_GLOBAL float* q = patch + hs_point_floats(i, j);
  q[0] = p.x;
  q[1] = p.y;
  q[2] = p.z;
  q[3] = w;
}
HS_FN HsVec3 hs_fetch_point(HS_GLOBAL const float* patch, int i, int j) {
  HS_GLOBAL const float* q = patch + hs_point_floats(i, j);
  return hs_v3(q[0], q[1], q[2]);
}

#endif /* HANDSYNTH_KERNELS_HS_LAYOUT_H */
