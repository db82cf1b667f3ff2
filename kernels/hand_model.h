/*
 * handsynth: the hand model's math, written once.
 *
 * This header is a C subset that compiles both as C++ (the oneTBB path includes it) and as
 * OpenCL C (the PoCL path prepends it to its kernel source). It holds:
 *   - forward kinematics: pose vector -> 21 joints + a frame per bone      (hs_skeleton)
 *   - the paper's control nets, joins, thumb, and our palm / caps           (hs_control_net)
 *   - rational bicubic evaluation on a fixed (u,v) grid with normals        (hs_eval_patch_row)
 *
 * Equation and section numbers refer to ../shared/paper/MODEL.md ("MODEL").
 * Units: millimetres; angles in radians (files carry degrees, the host converts).
 * Conventions: right hand, wrist point 0 at the origin, fingers toward -z, back of the hand
 * toward +y. Positive flexion bends toward the palm (-y): the paper's alpha = -flexion.
 *
 * Rules for this file: no C++ features (no references, templates, namespaces, overloads of our
 * own), float only, every pointer parameter carries an address-space macro.
 */
#ifndef HANDSYNTH_KERNELS_HAND_MODEL_H
#define HANDSYNTH_KERNELS_HAND_MODEL_H

#ifdef __OPENCL_VERSION__
/* Same rounding as the C++ build (-ffp-contract=off): no fused multiply-add. */
#pragma OPENCL FP_CONTRACT OFF
#ifdef cl_khr_fp64
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#define HS_HAVE_DOUBLE 1
#endif
#define HS_FN static inline
/* The rig: __global, one per pose or one for all (hs_control_nets' rig_stride). */
#define HS_RIG __global
#define HS_GLOBAL __global
#define HS_PRIVATE __private
#define HS_BASIS __constant
#define HS_RESTRICT restrict
#else
#include <math.h>
#define HS_FN static inline
#define HS_RIG
#define HS_GLOBAL
#define HS_PRIVATE
#define HS_BASIS
#define HS_RESTRICT __restrict__
#define HS_HAVE_DOUBLE 1
#endif

/* Angles go through double-precision sin/cos rounded to float: both libms (glibc, PoCL) are
 * then accurate enough that the two back ends get the same float almost always, which keeps
 * ill-conditioned normals (folds on the palm side of a strongly bent finger) in agreement.
 * Everything else is IEEE float arithmetic (+ - * / sqrt correctly rounded, no contraction). */
#ifdef HS_HAVE_DOUBLE
HS_FN float hs_cos(float a) {
  return (float)cos((double)a);
}
HS_FN float hs_sin(float a) {
  return (float)sin((double)a);
}
#else
HS_FN float hs_cos(float a) {
  return cos(a);
}
HS_FN float hs_sin(float a) {
  return sin(a);
}
#endif

/* ---- Fixed topology ------------------------------------------------------------------ */

/* Chains in joint order (MediaPipe/FreiHAND): 0 thumb, 1 index, 2 middle, 3 ring, 4 little. */
#define HS_NUM_CHAINS 5
/* Each chain: bone 0 is fixed to the hand (carpal base -> thumb CMC / finger MCP, our palm),
 * bones 1..3 move (thumb: metacarpal, proximal, distal; finger: proximal, middle, distal). */
#define HS_BONES_PER_CHAIN 4
#define HS_NUM_BONES (HS_NUM_CHAINS * HS_BONES_PER_CHAIN)
/* The wrist point 0, then one joint at the far end of each chain's bones. */
#define HS_NUM_JOINTS (1 + HS_NUM_BONES)
/* Canonical DOF vector: index, middle, ring, little (mcp_flex, mcp_abd, pip_flex, dip_flex),
 * thumb (cmc_flex, cmc_abd, mcp_flex, ip_flex), rot_x, rot_y, rot_z, tx, ty, tz. */
#define HS_NUM_DOFS 26
#define HS_DOF_ROT_X 20
#define HS_DOF_T_X 23

/* Patches per chain: upper + bottom for each of the 4 bones, then tip cap (upper, bottom),
 * then wrist cap (upper, bottom). */
#define HS_PATCHES_PER_CHAIN 12
#define HS_PATCH_TIP_CAP 8
#define HS_PATCH_WRIST_CAP 10
/* After the chains' slots, the palm sheet's (ours; HsRig.palm_rule = HS_PALM_SHEET, see
 * hs_palm_sheet): two rows of 4 dorsal and 4 palmar columns (index .. little), the thumb's
 * collar (two halves, upper and bottom each), 8 forearm patches and 8 end-dome patches (the
 * proximal palm row, forearm and dome are rigid in the hand frame). Every slot has a control
 * net; which slots are evaluated depends on the palm rule (host/model/topology). */
#define HS_PALM_BACK (HS_NUM_CHAINS * HS_PATCHES_PER_CHAIN) /* distal palm row, dorsal */
#define HS_PALM_FRONT (HS_PALM_BACK + 4)                    /* distal palm row, palmar */
#define HS_COLLAR (HS_PALM_FRONT + 4) /* proximal half upper, bottom; distal half upper, bottom */
#define HS_PALM_PROX_BACK (HS_COLLAR + 4) /* proximal palm row (rigid), dorsal */
#define HS_PALM_PROX_FRONT (HS_PALM_PROX_BACK + 4)
#define HS_FOREARM (HS_PALM_PROX_FRONT + 4)
#define HS_PALM_DOME (HS_FOREARM + 8)
#define HS_NUM_RIGID 24 /* proximal palm row, forearm, dome: from HS_PALM_PROX_BACK on */
/* The thumb's proximal, distal and tip patches are cut at u = 1/2 in the palm sheet (the collar
 * meets the thumb's MCP ring in two halves): the first halves stay in the chain's slots 4..9,
 * the second halves go here, in the same order. */
#define HS_THUMB_HALVES (HS_PALM_PROX_BACK + HS_NUM_RIGID)
#define HS_NUM_PATCHES (HS_THUMB_HALVES + 6)
/* Bicubic: 4 x 4 control points (x, y, z, w) per patch. */
#define HS_CTRL_PER_PATCH 16
#define HS_FLOATS_PER_CTRL_POINT 4

/* Which grid row of a patch collapses to a point (cap apex), from the patch index. */
#define HS_COLLAPSE_NONE 0
#define HS_COLLAPSE_V0 1
#define HS_COLLAPSE_V1 2

/* First DOF of chain c in the canonical vector (thumb last in the file order). */
HS_FN int hs_chain_dof(int c) {
  return c == 0 ? 16 : 4 * (c - 1);
}
/* Joint index of the chain's first movable joint (thumb CMC = 1, index MCP = 5, ...). */
HS_FN int hs_chain_root_joint(int c) {
  return 4 * c + 1;
}

/* The slot whose patch a slot's patch is the second half of (the thumb's cut patches), or the
 * slot itself. */
HS_FN int hs_first_half_slot(int slot) {
  return slot >= HS_THUMB_HALVES ? 4 + slot - HS_THUMB_HALVES : slot;
}

HS_FN int hs_patch_collapse(int patch) {
  int first = hs_first_half_slot(patch); /* halves collapse like their first halves */
  int slot = first % HS_PATCHES_PER_CHAIN;
  if (first >= HS_PALM_DOME) return HS_COLLAPSE_V1;
  if (first >= HS_PALM_BACK) return HS_COLLAPSE_NONE;
  if (slot == HS_PATCH_TIP_CAP || slot == HS_PATCH_WRIST_CAP) return HS_COLLAPSE_V1;
  if (slot == HS_PATCH_TIP_CAP + 1 || slot == HS_PATCH_WRIST_CAP + 1) return HS_COLLAPSE_V0;
  return HS_COLLAPSE_NONE;
}

/* ---- Hand profile as the kernels see it (flat floats; same layout in C++ and OpenCL C) -- */

typedef struct HsRig {
  float base[HS_NUM_CHAINS][3];         /* start of the fixed bone (carpal base), mm */
  float root[HS_NUM_CHAINS][3];         /* first movable joint (thumb CMC, finger MCP), mm */
  float fixed_dorsal[HS_NUM_CHAINS][3]; /* dorsal direction hint for the fixed bone */
  float rest_e[HS_NUM_CHAINS][3];       /* kinematic rest frame of the movable bones: */
  float rest_n[HS_NUM_CHAINS][3];       /*   e = flexion axis (flexion turns about -e), */
  float rest_d[HS_NUM_CHAINS][3];       /*   n = abduction axis, d = bone direction */
  float patch_roll_cos[HS_NUM_CHAINS];  /* patch frame = kinematic frame rolled about d */
  float patch_roll_sin[HS_NUM_CHAINS];
  float abd_sign[HS_NUM_CHAINS];                        /* +1: positive abduction turns about +n */
  float length[HS_NUM_CHAINS][3];                       /* movable bone lengths, mm */
  float half_width[HS_NUM_CHAINS][HS_BONES_PER_CHAIN];  /* w along e, mm */
  float half_height[HS_NUM_CHAINS][HS_BONES_PER_CHAIN]; /* t along n, mm */
  float section_weight[HS_NUM_CHAINS][4]; /* NURBS weight of control column i (all rows) */
  float tip_cap[HS_NUM_CHAINS];           /* axial length of the fingertip dome, mm */
  float tip_pad[HS_NUM_CHAINS];           /* fingertip pad depth (control offset), mm; 0 none */
  float wrist_cap[HS_NUM_CHAINS];         /* axial length of the wrist-end dome, mm */
  float joint_rule; /* HS_JOINT_PAPER (MODEL section 6) or HS_JOINT_BALL (ours, see below) */
  /* The palm (ours, the paper has none): HS_PALM_TUBES, each chain's fixed bone wrapped like a
   * finger bone and closed by a wrist dome (the `paper` profile), or HS_PALM_SHEET, one
   * continuous surface (hs_palm_sheet). The rest is the sheet's, in hand coordinates (before
   * the global motion), computed once per profile by the host (host/model/palm.cpp). */
  float palm_rule;
  float palm_web[5][3];           /* web points: the knuckle rings' side points, radial to ulnar */
  float palm_web_handle[2][5][3]; /* row-2 side point = web point + this: [0] dorsal sheet,
                                     [1] palmar sheet (the palm stays thick between the
                                     knuckles; the two sheets meet at the web point only) */
  float palm_rows[8][2][4][3];    /* rigid rows j = 0 (mid-palm section), 1 of the distal row's
                                     dorsal [0..3] and palmar [4..7] columns, [i][j] as on an
                                     upper patch */
  float collar_handle[2][7][3];   /* bulge of the collar's row 1 at its 7 columns (two halves):
                                     [0] dorsal, [1] palmar */
  float palm_handle_ratio;        /* palm handle at a knuckle ring / the finger's handle */
  float forearm_length;           /* mm; 0: no forearm, the dome closes the wrist row */
  float rigid[HS_NUM_RIGID][HS_CTRL_PER_PATCH][3]; /* proximal palm, forearm, dome nets
                                                      (slot order), hand coordinates */
} HsRig;

#define HS_PALM_TUBES 0.0f
#define HS_PALM_SHEET 1.0f

/* How consecutive bones' patches meet (HsRig.joint_rule; a float so HsRig is all floats). */
#define HS_JOINT_PAPER 0.0f
#define HS_JOINT_BALL 1.0f

/* ---- Small vector algebra ------------------------------------------------------------- */

typedef struct HsVec3 {
  float x, y, z;
} HsVec3;

HS_FN HsVec3 hs_v3(float x, float y, float z) {
  HsVec3 r;
  r.x = x;
  r.y = y;
  r.z = z;
  return r;
}
HS_FN HsVec3 hs_add(HsVec3 a, HsVec3 b) {
  return hs_v3(a.x + b.x, a.y + b.y, a.z + b.z);
}
HS_FN HsVec3 hs_sub(HsVec3 a, HsVec3 b) {
  return hs_v3(a.x - b.x, a.y - b.y, a.z - b.z);
}
HS_FN HsVec3 hs_scale(HsVec3 a, float s) {
  return hs_v3(a.x * s, a.y * s, a.z * s);
}
HS_FN float hs_dot(HsVec3 a, HsVec3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
HS_FN HsVec3 hs_cross(HsVec3 a, HsVec3 b) {
  return hs_v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
HS_FN HsVec3 hs_normalize(HsVec3 a) {
  float len2 = hs_dot(a, a);
  return len2 > 0.0f ? hs_scale(a, 1.0f / sqrt(len2)) : a;
}
HS_FN HsVec3 hs_load3(HS_RIG const float* p) {
  return hs_v3(p[0], p[1], p[2]);
}

/* Rodrigues: v turned by angle (radians) about the unit axis a, right-handed. */
HS_FN HsVec3 hs_rotate(HsVec3 v, HsVec3 a, float angle) {
  float c = hs_cos(angle), s = hs_sin(angle);
  HsVec3 r = hs_add(hs_scale(v, c), hs_scale(hs_cross(a, v), s));
  return hs_add(r, hs_scale(a, hs_dot(a, v) * (1.0f - c)));
}

/* ---- Skeleton (MODEL section 2) ------------------------------------------------------- */

/* One bone: start point, patch frame (unit d along the bone, n dorsal, e = d x n), length. */
typedef struct HsBone {
  HsVec3 start, d, n, e;
  float length;
} HsBone;

typedef struct HsSkeleton {
  HsVec3 joint[HS_NUM_JOINTS];
  HsBone bone[HS_NUM_BONES];             /* bone index = chain * 4 + b */
  HsVec3 origin, axis_x, axis_y, axis_z; /* the hand frame after the global motion */
} HsSkeleton;

/* A kinematic frame turned about a unit axis. */
typedef struct HsFrame {
  HsVec3 e, n, d;
} HsFrame;

HS_FN HsFrame hs_frame_rotate(HsFrame f, HsVec3 axis, float angle) {
  HsFrame r;
  r.e = hs_rotate(f.e, axis, angle);
  r.n = hs_rotate(f.n, axis, angle);
  r.d = hs_rotate(f.d, axis, angle);
  return r;
}

/* Patch frame of a movable bone: the kinematic frame rolled about d (our addition; the paper's
 * thumb, MODEL section 7, has its upper patch facing +y while it flexes in the xz plane). */
HS_FN void hs_set_bone(HS_PRIVATE HsBone* b, HsVec3 start, HsFrame k, float length, float rc,
                       float rs) {
  b->start = start;
  b->d = k.d;
  b->n = hs_add(hs_scale(k.n, rc), hs_scale(k.e, rs));
  b->e = hs_cross(b->d, b->n);
  b->length = length;
}

/* Global rotation R = Rz(rot_z) * Ry(rot_y) * Rx(rot_x): x is applied first. */
HS_FN HsVec3 hs_global_rotate(HsVec3 v, float rx, float ry, float rz) {
  float c, s, t;
  c = hs_cos(rx);
  s = hs_sin(rx);
  t = v.y * c - v.z * s;
  v.z = v.y * s + v.z * c;
  v.y = t;
  c = hs_cos(ry);
  s = hs_sin(ry);
  t = v.x * c + v.z * s;
  v.z = -v.x * s + v.z * c;
  v.x = t;
  c = hs_cos(rz);
  s = hs_sin(rz);
  t = v.x * c - v.y * s;
  v.y = v.x * s + v.y * c;
  v.x = t;
  return v;
}

/*
 * Forward kinematics. dof: HS_NUM_DOFS values, radians and mm, canonical order.
 * Fixed bone 0 of every chain runs from the carpal base to the root joint; bone 1 turns at the
 * root by abduction (about the rest n) then flexion (about -e of the abducted frame); bones 2
 * and 3 flex about -e of their parent (MODEL section 2: a bone's angle is the sum of the joint
 * angles before it). Finally the global rotation and translation move everything.
 */
HS_FN void hs_skeleton(HS_RIG const HsRig* rig, const HS_PRIVATE float* dof,
                       HS_PRIVATE HsSkeleton* sk) {
  int c, b;
  float rx = dof[HS_DOF_ROT_X], ry = dof[HS_DOF_ROT_X + 1], rz = dof[HS_DOF_ROT_X + 2];
  HsVec3 t = hs_v3(dof[HS_DOF_T_X], dof[HS_DOF_T_X + 1], dof[HS_DOF_T_X + 2]);
  sk->joint[0] = hs_v3(0.0f, 0.0f, 0.0f);
  for (c = 0; c < HS_NUM_CHAINS; ++c) {
    const HS_PRIVATE float* q = dof + hs_chain_dof(c);
    int j0 = hs_chain_root_joint(c);
    float rc = rig->patch_roll_cos[c], rs = rig->patch_roll_sin[c];
    HsVec3 base = hs_load3(rig->base[c]);
    HsVec3 root = hs_load3(rig->root[c]);
    HsVec3 p;
    HsFrame k;
    HS_PRIVATE HsBone* fixed = &sk->bone[c * HS_BONES_PER_CHAIN];

    /* Fixed bone: direction base -> root, dorsal normal from the hint, orthogonalized. */
    HsVec3 hint = hs_load3(rig->fixed_dorsal[c]);
    fixed->start = base;
    fixed->length = sqrt(hs_dot(hs_sub(root, base), hs_sub(root, base)));
    fixed->d = hs_normalize(hs_sub(root, base));
    fixed->n = hs_normalize(hs_sub(hint, hs_scale(fixed->d, hs_dot(hint, fixed->d))));
    fixed->e = hs_cross(fixed->d, fixed->n);

    k.e = hs_load3(rig->rest_e[c]);
    k.n = hs_load3(rig->rest_n[c]);
    k.d = hs_load3(rig->rest_d[c]);
    k = hs_frame_rotate(k, k.n, rig->abd_sign[c] * q[1]);
    p = root;
    sk->joint[j0] = root;
    for (b = 1; b < HS_BONES_PER_CHAIN; ++b) {
      float flex = q[b == 1 ? 0 : b];
      k = hs_frame_rotate(k, hs_scale(k.e, -1.0f), flex);
      hs_set_bone(&sk->bone[c * HS_BONES_PER_CHAIN + b], p, k, rig->length[c][b - 1], rc, rs);
      p = hs_add(p, hs_scale(k.d, rig->length[c][b - 1]));
      sk->joint[j0 + b] = p;
    }
  }

  /* Global rigid motion. */
  sk->origin = t;
  sk->axis_x = hs_global_rotate(hs_v3(1.0f, 0.0f, 0.0f), rx, ry, rz);
  sk->axis_y = hs_global_rotate(hs_v3(0.0f, 1.0f, 0.0f), rx, ry, rz);
  sk->axis_z = hs_global_rotate(hs_v3(0.0f, 0.0f, 1.0f), rx, ry, rz);
  for (c = 0; c < HS_NUM_JOINTS; ++c)
    sk->joint[c] = hs_add(hs_global_rotate(sk->joint[c], rx, ry, rz), t);
  for (b = 0; b < HS_NUM_BONES; ++b) {
    HS_PRIVATE HsBone* bone = &sk->bone[b];
    bone->start = hs_add(hs_global_rotate(bone->start, rx, ry, rz), t);
    bone->d = hs_global_rotate(bone->d, rx, ry, rz);
    bone->n = hs_global_rotate(bone->n, rx, ry, rz);
    bone->e = hs_global_rotate(bone->e, rx, ry, rz);
  }
}

/* ---- Control nets (MODEL sections 4-7) ------------------------------------------------ */

/* Control points are stored per patch as 16 x (x, y, z, w), point [i][j] at (i * 4 + j) * 4:
 * i = 0..3 across (parameter u), j = 0..3 along (parameter v). Cartesian, weight separate. */

/* Cross-section polygon of MODEL section 4: s = (-1,-1,1,1), h = (0,1,1,0). */
HS_FN float hs_section_s(int i) {
  return i < 2 ? -1.0f : 1.0f;
}
HS_FN float hs_section_h(int i) {
  return (i == 1 || i == 2) ? 1.0f : 0.0f;
}

HS_FN void hs_store_point(HS_GLOBAL float* patch, int i, int j, HsVec3 p, float w) {
  HS_GLOBAL float* q = patch + (i * 4 + j) * 4;
  q[0] = p.x;
  q[1] = p.y;
  q[2] = p.z;
  q[3] = w;
}
HS_FN HsVec3 hs_fetch_point(HS_GLOBAL const float* patch, int i, int j) {
  HS_GLOBAL const float* q = patch + (i * 4 + j) * 4;
  return hs_v3(q[0], q[1], q[2]);
}

/* Upper patch of a bone, unjoined (MODEL section 4, vector form of eqs. (1)-(9)):
 *   H[i][j] = start + (j/3) L d + s_i w e + h_i t n. */
HS_FN HsVec3 hs_upper_point(HsBone b, float w, float t, int i, int j) {
  HsVec3 p = hs_add(b.start, hs_scale(b.d, b.length * (float)j / 3.0f));
  p = hs_add(p, hs_scale(b.e, hs_section_s(i) * w));
  return hs_add(p, hs_scale(b.n, hs_section_h(i) * t));
}

/* Bottom patch from the upper one (MODEL eq. (10)): columns 0 and 3 are shared, columns 1 and
 * 2 are the point reflection of the upper inner points through the shared side points, and v
 * runs the other way, so D[i][3 - j] pairs with H[i][j] and the normal points out. */
HS_FN void hs_reflect_bottom(HS_GLOBAL float* bottom, HS_GLOBAL const float* upper,
                             HS_RIG const float* weight) {
  int j;
  for (j = 0; j < 4; ++j) {
    HsVec3 h0 = hs_fetch_point(upper, 0, j), h3 = hs_fetch_point(upper, 3, j);
    HsVec3 d1 = hs_sub(hs_scale(h0, 2.0f), hs_fetch_point(upper, 1, j));
    HsVec3 d2 = hs_sub(hs_scale(h3, 2.0f), hs_fetch_point(upper, 2, j));
    hs_store_point(bottom, 0, 3 - j, h0, weight[0]);
    hs_store_point(bottom, 1, 3 - j, d1, weight[1]);
    hs_store_point(bottom, 2, 3 - j, d2, weight[2]);
    hs_store_point(bottom, 3, 3 - j, h3, weight[3]);
  }
}

/* Quarter-circle Bezier constant: 4/3 (sqrt(2) - 1). */
#define HS_KAPPA 0.5522847498f

/* Fingertip pad (ours; HsRig.tip_pad, the paper's fingers have none): the distal bone's row 2
 * side points move pad / 2 toward the palm, so eq. (10)'s reflection through them puts the two
 * palm points of that row pad deeper and leaves the back as it was. Row 2 only: rows 0-1 carry
 * the DIP join (C1), and the tip dome's row 1 is tilted to match (G1 across the tip ring, in
 * hs_control_net). The pad's surface depth at its centre (u = 1/2, v = 2/3) is
 * (4/9)(3/4 + 1/8) pad = 0.39 pad with weights 1; the bottom patch is rebuilt here. */
HS_FN void hs_tip_pad(HS_GLOBAL float* distal, HsBone tip, float pad, HS_RIG const float* weight) {
  int i;
  for (i = 0; i < 4; i += 3)
    hs_store_point(distal, i, 2, hs_sub(hs_fetch_point(distal, i, 2), hs_scale(tip.n, 0.5f * pad)),
                   weight[i]);
  hs_reflect_bottom(distal + HS_CTRL_PER_PATCH * 4, distal, weight);
}

/* Dome cap on the ring row `ring` of an upper patch (our addition, the paper has no caps):
 * row 0 is the ring itself (shared bit for bit), rows 1-2 follow a quarter circle of axial
 * length `len` along `axis`, row 3 collapses to the apex. `flip` reverses i so that the normal
 * (d/du x d/dv) points out when the dome faces backwards along the bone (wrist end). */
HS_FN void hs_cap_upper(HS_GLOBAL float* cap, HS_GLOBAL const float* upper, int ring, int flip,
                        HsVec3 centre, HsVec3 axis, float len, HS_RIG const float* weight) {
  int i;
  HsVec3 apex = hs_add(centre, hs_scale(axis, len));
  for (i = 0; i < 4; ++i) {
    int src = flip ? 3 - i : i;
    HsVec3 r = hs_fetch_point(upper, src, ring);
    HsVec3 off = hs_sub(r, centre);
    hs_store_point(cap, i, 0, r, weight[src]);
    hs_store_point(cap, i, 1, hs_add(r, hs_scale(axis, HS_KAPPA * len)), weight[src]);
    hs_store_point(cap, i, 2, hs_add(apex, hs_scale(off, HS_KAPPA)), weight[src]);
    hs_store_point(cap, i, 3, apex, weight[src]);
  }
}

/* MODEL section 6 joins of one chain's unjoined upper patches, then the bottom patches (the
 * `paper` profile's rule; see hs_control_net). */
HS_FN void hs_join_paper(const HS_PRIVATE HsSkeleton* sk, int c, HS_GLOBAL float* chain,
                         HS_RIG const float* weight) {
  int b, i;
  /* MODEL section 6, palm side: the bottom patches meet C0, with a crease when the joint
   * bends. Their shared boundary row keeps the side points of the joined back row (the seam
   * must close); its two inner points move from the C1 position (the reflection of the joined
   * back row, the midpoint of their neighbours) toward Q, the mean of the two bones' unjoined
   * bottom end points (eq. (10) on the unjoined rows, on the palm side of the joint), by
   * f = 1 - cos(bend) clamped to [0, 1]: smooth when straight, a sharp crease at 90 deg. */
  HsVec3 crease[HS_BONES_PER_CHAIN - 1][2];
  for (b = 0; b + 1 < HS_BONES_PER_CHAIN; ++b) {
    HS_GLOBAL const float* h1 = chain + (2 * b) * HS_CTRL_PER_PATCH * 4;
    HS_GLOBAL const float* h2 = chain + (2 * b + 2) * HS_CTRL_PER_PATCH * 4;
    float f = 1.0f - hs_dot(sk->bone[c * HS_BONES_PER_CHAIN + b].d,
                            sk->bone[c * HS_BONES_PER_CHAIN + b + 1].d);
    f = f < 0.0f ? 0.0f : (f > 1.0f ? 1.0f : f);
    for (i = 1; i <= 2; ++i) {
      int side = i == 1 ? 0 : 3;
      HsVec3 s1 = hs_fetch_point(h1, side, 2), s2 = hs_fetch_point(h2, side, 1);
      HsVec3 m_side = hs_scale(hs_add(s1, s2), 0.5f);
      HsVec3 m_in = hs_scale(hs_add(hs_fetch_point(h1, i, 2), hs_fetch_point(h2, i, 1)), 0.5f);
      HsVec3 smooth = hs_sub(hs_scale(m_side, 2.0f), m_in);
      HsVec3 u1 = hs_sub(hs_scale(hs_fetch_point(h1, side, 3), 2.0f), hs_fetch_point(h1, i, 3));
      HsVec3 u2 = hs_sub(hs_scale(hs_fetch_point(h2, side, 0), 2.0f), hs_fetch_point(h2, i, 0));
      HsVec3 q = hs_scale(hs_add(u1, u2), 0.5f);
      crease[b][i - 1] = hs_add(smooth, hs_scale(hs_sub(q, smooth), f));
    }
  }
  /* MODEL section 6, back: C1 midpoint join. */
  for (b = 0; b + 1 < HS_BONES_PER_CHAIN; ++b) {
    HS_GLOBAL float* h1 = chain + (2 * b) * HS_CTRL_PER_PATCH * 4;
    HS_GLOBAL float* h2 = chain + (2 * b + 2) * HS_CTRL_PER_PATCH * 4;
    for (i = 0; i < 4; ++i) {
      HsVec3 m = hs_scale(hs_add(hs_fetch_point(h1, i, 2), hs_fetch_point(h2, i, 1)), 0.5f);
      hs_store_point(h1, i, 3, m, weight[i]);
      hs_store_point(h2, i, 0, m, weight[i]);
    }
  }
  /* MODEL eq. (10): bottom patches by reflection, then the crease rows at the joints (the
   * bottom patch runs v backwards: its row j = 0 is at the bone's end). */
  for (b = 0; b < HS_BONES_PER_CHAIN; ++b)
    hs_reflect_bottom(chain + (2 * b + 1) * HS_CTRL_PER_PATCH * 4,
                      chain + (2 * b) * HS_CTRL_PER_PATCH * 4, weight);
  for (b = 0; b + 1 < HS_BONES_PER_CHAIN; ++b)
    for (i = 1; i <= 2; ++i) {
      hs_store_point(chain + (2 * b + 1) * HS_CTRL_PER_PATCH * 4, i, 0, crease[b][i - 1],
                     weight[i]);
      hs_store_point(chain + (2 * b + 3) * HS_CTRL_PER_PATCH * 4, i, 3, crease[b][i - 1],
                     weight[i]);
    }
}

/*
 * Ball joints (ours; the default profile's rule, HsRig.joint_rule = HS_JOINT_BALL). The paper's
 * C1 midpoint join places the shared back row at the midpoint of H1[i][2] and H2[i][1], which
 * cuts the corner of a bent joint: from about 60 deg the joint centre leaves the skin and the
 * finger loses volume (a fifth of it in a fist). Here every joint is a ring around the joint
 * centre J instead, in the bisecting frame of the two bones (d_b = the mean direction, n_b,
 * e_b = d_b x n_b), with the two bones' mean half-sizes w, t and c = cos(bend/2),
 * s = sin(bend/2):
 *   back points (i = 1, 2):  R[i] = J + s_i w e_b + t_r n_b,
 *                            t_r = t (m / c + (1 - m) / c^(3/4)),  m = HS_BALL_MITER
 *   palm points (reflected): P[i] = J + s_i w e_b - t_p n_b,
 *                            t_p = max(t, min(t / c^(3/4), f / s))
 *   side points (i = 0, 3):  R[i] = J + s_i w e_b + (t_r - t_p) / 2 n_b
 * The back (the outer side of a flexed joint) is pushed out toward the miter of the two tubes
 * (t / c), which keeps the finger's volume. On the palm side (the inner side) the ring point
 * lies t_p s along each bone from the joint: t / c^(3/4) keeps the joint centre deep, but on a
 * short phalanx bent at both ends (a little finger's middle phalanx at PIP 110 and DIP 90) the
 * two joints would eat its whole palm side; so the shift is held to f = HS_BALL_PALM_SHARE of
 * the bone's share (half its length between two joints, 2L/3 next to an unjoined end), never
 * below the circle about J (t: skin folds there). The side points sit halfway, so eq. (10)'s
 * reflection through them gives exactly P.
 * The rows next to the ring are R[i] -+ a_i d_b on the two bones: the three are collinear and
 * equally spaced, so the join is C1 (tangent and speed) across the ring, the paper's back-side
 * continuity. Handle lengths:
 *   back a_b = min(L/3, (t (1 + HS_BALL_BULGE) - t_r c) / s): L/3 (the unjoined spacing, L the
 *     shorter bone) when straight, shrinking with the bend so that the control polygon, and with
 *     it the surface (convex hull), rises at most HS_BALL_BULGE t above the section's extent;
 *   palm a_p = min(a_b, HS_BALL_PALM_FILL F / (k c)) for both bones, F the palm side's free
 *     length on the bone (its length less the palm points' shifts at joined ends, or its
 *     unjoined rows at L/3, 2L/3) shared by its k joined ends: the palm polygon never folds
 *     back over itself, whatever the neighbouring joint does;
 *   side a_s = (a_b + a_p) / 2, so that the reflection's palm handle is a_p.
 * Measured on the default profile (tests/test_knuckles.cpp): a finger bent to all its limits
 * keeps its volume within about 2%, joint centres stay at least 0.83 of the local half-thickness
 * under the skin.
 * Every control point of a bone lies on its own side of the bisecting plane, so the two bones'
 * surfaces cannot cross at the joint (palm side included). Unjoined ends (the wrist end of
 * bone 0, the tip end of bone 3) keep MODEL section 4's rows. Straight, this is MODEL section
 * 4's unjoined section (t_r = t, a = L/3).
 */
#define HS_BALL_BULGE 0.45f
#define HS_BALL_MITER 0.6f
#define HS_BALL_PALM_FILL 0.8f
#define HS_BALL_PALM_SHARE 0.7f
HS_FN void hs_join_ball(HS_RIG const HsRig* rig, const HS_PRIVATE HsSkeleton* sk, int c,
                        HS_GLOBAL float* chain, HS_RIG const float* weight) {
  int b, i, k;
  HsVec3 db[HS_BONES_PER_CHAIN - 1], eb[HS_BONES_PER_CHAIN - 1], nb[HS_BONES_PER_CHAIN - 1];
  float w[HS_BONES_PER_CHAIN - 1], t[HS_BONES_PER_CHAIN - 1], tr[HS_BONES_PER_CHAIN - 1];
  float tp[HS_BONES_PER_CHAIN - 1];
  float ab[HS_BONES_PER_CHAIN - 1], cos_half[HS_BONES_PER_CHAIN - 1];
  float shift[HS_BONES_PER_CHAIN - 1]; /* the palm points' shift t_p s along either bone */
  for (b = 0; b + 1 < HS_BONES_PER_CHAIN; ++b) {
    HsBone b1 = sk->bone[c * HS_BONES_PER_CHAIN + b];
    HsBone b2 = sk->bone[c * HS_BONES_PER_CHAIN + b + 1];
    db[b] = hs_normalize(hs_add(b1.d, b2.d));
    eb[b] = hs_normalize(hs_cross(db[b], hs_add(b1.n, b2.n)));
    nb[b] = hs_cross(eb[b], db[b]);
    w[b] = 0.5f * (rig->half_width[c][b] + rig->half_width[c][b + 1]);
    t[b] = 0.5f * (rig->half_height[c][b] + rig->half_height[c][b + 1]);
    /* Half-angle of the bend from its cosine (no inverse trigonometry: both back ends round
     * sqrt alike). */
    float cos_bend = hs_dot(b1.d, b2.d);
    cos_bend = cos_bend > 1.0f ? 1.0f : (cos_bend < -1.0f ? -1.0f : cos_bend);
    float ch = sqrt(0.5f * (1.0f + cos_bend)), sh = sqrt(0.5f * (1.0f - cos_bend));
    float spacing = (b1.length < b2.length ? b1.length : b2.length) / 3.0f;
    float root_half = sqrt(ch);
    float tr34 = t[b] / (root_half * sqrt(root_half));
    tr[b] = HS_BALL_MITER * (t[b] / ch) + (1.0f - HS_BALL_MITER) * tr34;
    tp[b] = tr34;
    for (k = b; k <= b + 1; ++k) {
      float len = sk->bone[c * HS_BONES_PER_CHAIN + k].length;
      int both = k > 0 && k + 1 < HS_BONES_PER_CHAIN;
      float share = HS_BALL_PALM_SHARE * (both ? 0.5f * len : 2.0f * len / 3.0f);
      if (tp[b] * sh > share) tp[b] = share / sh;
    }
    tp[b] = tp[b] > t[b] ? tp[b] : t[b];
    float rise = t[b] * (1.0f + HS_BALL_BULGE) - tr[b] * ch;
    ab[b] = sh * spacing > rise ? rise / sh : spacing;
    cos_half[b] = ch;
    shift[b] = tp[b] * sh;
  }
  for (b = 0; b + 1 < HS_BONES_PER_CHAIN; ++b) {
    HsBone b2 = sk->bone[c * HS_BONES_PER_CHAIN + b + 1];
    HS_GLOBAL float* h1 = chain + (2 * b) * HS_CTRL_PER_PATCH * 4;
    HS_GLOBAL float* h2 = chain + (2 * b + 2) * HS_CTRL_PER_PATCH * 4;
    float ap = ab[b];
    for (k = b; k <= b + 1; ++k) { /* the two bones at joint b */
      float len = sk->bone[c * HS_BONES_PER_CHAIN + k].length;
      float lo = k > 0 ? shift[k - 1] : len / 3.0f;
      float hi = k + 1 < HS_BONES_PER_CHAIN ? len - shift[k] : 2.0f * len / 3.0f;
      float joined = (k > 0 ? 1.0f : 0.0f) + (k + 1 < HS_BONES_PER_CHAIN ? 1.0f : 0.0f);
      float share = HS_BALL_PALM_FILL * (hi - lo) / (joined * cos_half[b]);
      share = share > 0.0f ? share : 0.0f;
      ap = ap < share ? ap : share;
    }
    for (i = 0; i < 4; ++i) {
      int side = i == 0 || i == 3;
      float h = side ? 0.5f * (tr[b] - tp[b]) : tr[b];
      float a = side ? 0.5f * (ab[b] + ap) : ab[b];
      HsVec3 ring =
          hs_add(b2.start, hs_add(hs_scale(eb[b], hs_section_s(i) * w[b]), hs_scale(nb[b], h)));
      hs_store_point(h1, i, 3, ring, weight[i]);
      hs_store_point(h2, i, 0, ring, weight[i]);
      hs_store_point(h1, i, 2, hs_sub(ring, hs_scale(db[b], a)), weight[i]);
      hs_store_point(h2, i, 1, hs_add(ring, hs_scale(db[b], a)), weight[i]);
    }
  }
  for (b = 0; b < HS_BONES_PER_CHAIN; ++b)
    hs_reflect_bottom(chain + (2 * b + 1) * HS_CTRL_PER_PATCH * 4,
                      chain + (2 * b) * HS_CTRL_PER_PATCH * 4, weight);
}

/* Centre of chain c's fingertip dome (the distal bone's end) and its apex, the tip of the
 * skin: the tip cap below is built on these, and the fingertip keypoints are the apexes. */
HS_FN HsVec3 hs_tip_centre(const HS_PRIVATE HsSkeleton* sk, int c) {
  HsBone tip = sk->bone[c * HS_BONES_PER_CHAIN + HS_BONES_PER_CHAIN - 1];
  return hs_add(tip.start, hs_scale(tip.d, tip.length));
}
HS_FN HsVec3 hs_tip_apex(HS_RIG const HsRig* rig, const HS_PRIVATE HsSkeleton* sk, int c) {
  return hs_add(
      hs_tip_centre(sk, c),
      hs_scale(sk->bone[c * HS_BONES_PER_CHAIN + HS_BONES_PER_CHAIN - 1].d, rig->tip_cap[c]));
}

/* A vector and a point given in hand coordinates, in the posed hand frame. */
HS_FN HsVec3 hs_hand_vector(const HS_PRIVATE HsSkeleton* sk, HS_RIG const float* v) {
  return hs_add(hs_add(hs_scale(sk->axis_x, v[0]), hs_scale(sk->axis_y, v[1])),
                hs_scale(sk->axis_z, v[2]));
}
HS_FN HsVec3 hs_hand_point(const HS_PRIVATE HsSkeleton* sk, HS_RIG const float* p) {
  return hs_add(sk->origin, hs_hand_vector(sk, p));
}

/* A cubic Bezier (4 points) cut at t = 1/2 (de Casteljau): out[0..3] the first half, out[3..6]
 * the second (out[3] is the point on the curve). */
HS_FN void hs_split_cubic(const HS_PRIVATE HsVec3* p, HS_PRIVATE HsVec3* out) {
  HsVec3 a = hs_scale(hs_add(p[0], p[1]), 0.5f), b = hs_scale(hs_add(p[1], p[2]), 0.5f);
  HsVec3 c = hs_scale(hs_add(p[2], p[3]), 0.5f);
  HsVec3 ab = hs_scale(hs_add(a, b), 0.5f), bc = hs_scale(hs_add(b, c), 0.5f);
  out[0] = p[0];
  out[1] = a;
  out[2] = ab;
  out[3] = hs_scale(hs_add(ab, bc), 0.5f);
  out[4] = bc;
  out[5] = c;
  out[6] = p[3];
}

/* Cut a patch at u = 1/2 (each row j of 4 points across, de Casteljau): the same surface as two
 * patches, `first` (u in [0, 1/2]) and `second`; first may be the patch itself. Weights 1. */
HS_FN void hs_split_patch_u(HS_GLOBAL float* first, HS_GLOBAL float* second,
                            HS_GLOBAL const float* patch) {
  int i, j;
  for (j = 0; j < 4; ++j) {
    HsVec3 p[4], q[7];
    for (i = 0; i < 4; ++i) p[i] = hs_fetch_point(patch, i, j);
    hs_split_cubic(p, q);
    for (i = 0; i < 4; ++i) {
      hs_store_point(first, i, j, q[i], 1.0f);
      hs_store_point(second, i, j, q[3 + i], 1.0f);
    }
  }
}

/* Row 2 of a palm column at point i of a finger's knuckle ring: the ring point minus ratio
 * times the finger's handle there (collinear: G1 across the ring). h, hb: the finger's first
 * upper and bottom patches; palmar selects the bottom ring (its upper-order row 0 is stored
 * row 3, row 1 stored row 2). */
HS_FN HsVec3 hs_palm_row2(HS_GLOBAL const float* h, HS_GLOBAL const float* hb, int i, float ratio,
                          int palmar) {
  HsVec3 ring = palmar ? hs_fetch_point(hb, i, 3) : hs_fetch_point(h, i, 0);
  HsVec3 next = palmar ? hs_fetch_point(hb, i, 2) : hs_fetch_point(h, i, 1);
  return hs_sub(ring, hs_scale(hs_sub(next, ring), ratio));
}

/*
 * The palm sheet (ours; HsRig.palm_rule = HS_PALM_SHEET, the default profile). It replaces
 * the fixed bones' tubes and wrist domes with one closed surface from the knuckles to the
 * forearm:
 *   - Two rows of 4 dorsal and 4 palmar columns (k = 0 index .. 3 little). Neighbouring columns
 *     share their side columns; the dorsal and palmar little-finger columns share the ulnar
 *     edge. The proximal row (wrist to the mid-palm section) is rigid: the profile's
 *     cross-sections (dorsal arch, palm hollow, hypothenar; host/model/palm.cpp), G1 along z with
 *     the forearm and the distal row. The distal row: rows 0-1 rigid (the mid-palm section and
 *     its handle), row 3 the knuckle ring, row 2 its handle.
 *   - Knuckle ring of finger k: the ball ring of hs_join_ball at the MCP, except its two side
 *     points, which are the fixed web points W[k], W[k + 1] shared with the neighbouring
 *     fingers. The finger's first patch starts on this ring with the ball join's handle, the
 *     palm ends on it with ratio times that handle: collinear rows, so the knuckle is G1 across
 *     the ring on both sides. At a web point between two fingers the palm's handle row takes the
 *     mean of the two fingers' row-2 points (fixed at rest on the back, following them on the
 *     palm side), so the rings' V there stays in the distal row; C0 at the web points.
 *   - The thumb's collar replaces the thumb metacarpal's two patches: from the lens (the radial
 *     sides of the dorsal and palmar index columns, one cubic per palm row) to the thumb's MCP
 *     ring with the ball join's rows there, in two halves (one per lens cubic; the ring rows cut
 *     at u = 1/2), so the thumb enters the palm through the thenar eminence and the first web.
 *     The thumb's proximal, distal and tip patches are cut the same way (hs_split_patch_u): the
 *     same surface, meeting the collar's halves sample for sample.
 *   - The forearm (HsRig.forearm_length > 0) and the end dome are rigid patches.
 * Weights are 1 throughout (the profile loader requires it): the cuts are polynomial.
 * Collar shape constants: HS_COLLAR_SIDE_HANDLE shortens the ring's handle at its two side
 * points (the collar turns toward the lens corners there), HS_COLLAR_LEAN tilts row 1 out of the
 * palm across the lens (so the collar never leaves the lens inward, wherever the thumb is).
 * The profile's bulge of row 1 (HsRig.collar_handle) is fixed in the hand frame, but the ring
 * moves: at strong CMC flexion the thumb's MCP ring swings palmar and ulnar of the dorsal lens,
 * and the dorsal bulge (back and radially out) then points away from row 2, so each v-curve left
 * the lens away from the ring and turned back within its first few samples (a hook at the lens:
 * inward normals and flipped triangles there at T = 4). So the bulge never points back along the
 * chord from the lens to row 2: a backward part along the chord is mirrored forward (the bulge
 * keeps its length and its part across the chord). In the rest pose and wherever the bulge
 * already points toward the ring (so far the palmar sheet in every pose probed) nothing
 * changes; the reflection is continuous in the pose.
 */
#define HS_COLLAR_SIDE_HANDLE 0.35f
#define HS_COLLAR_LEAN 0.8f
HS_FN void hs_palm_sheet(HS_RIG const HsRig* rig, const HS_PRIVATE HsSkeleton* sk,
                         HS_GLOBAL float* out) {
  const int stride = HS_CTRL_PER_PATCH * 4;
  int k, i, j, m;
  HsVec3 web[5], web_handle[2][5];
  float ratio = rig->palm_handle_ratio;
  for (k = 0; k < 5; ++k) web[k] = hs_hand_point(sk, rig->palm_web[k]);
  for (k = 0; k < 5; ++k) {
    web_handle[0][k] = hs_hand_vector(sk, rig->palm_web_handle[0][k]);
    web_handle[1][k] = hs_hand_vector(sk, rig->palm_web_handle[1][k]);
  }
  /* The knuckle rings' side points move to the web points, their handles kept. */
  for (k = 0; k < 4; ++k) {
    HS_RIG const float* weight = rig->section_weight[k + 1];
    HS_GLOBAL float* h = out + ((k + 1) * HS_PATCHES_PER_CHAIN + 2) * stride;
    for (i = 0; i < 4; i += 3) {
      HsVec3 w = web[k + (i == 3)];
      HsVec3 handle = hs_sub(hs_fetch_point(h, i, 1), hs_fetch_point(h, i, 0));
      hs_store_point(h, i, 0, w, weight[i]);
      hs_store_point(h, i, 1, hs_add(w, handle), weight[i]);
    }
    hs_reflect_bottom(h + stride, h, weight);
  }
  for (k = 0; k < 4; ++k) {
    HS_GLOBAL const float* h = out + ((k + 1) * HS_PATCHES_PER_CHAIN + 2) * stride;
    HS_GLOBAL const float* hb = h + stride;
    HS_GLOBAL float* back = out + (HS_PALM_BACK + k) * stride;
    HS_GLOBAL float* front = out + (HS_PALM_FRONT + k) * stride;
    for (i = 0; i < 4; ++i) {
      int wk = k + (i == 3);
      /* Dorsal: rows as on an upper patch. Palmar: the bottom ring (row j = 0 of the finger's
       * bottom patch in upper order is its stored row 3) and v reversed on store. Row 2: the
       * ring's handle scaled by the ratio (G1 across the ring); at a web point between two
       * fingers, the mean of the two neighbouring fingers' row-2 points there, so the handle
       * row has no notch: fixed at their rest positions on the back (host/model/palm.cpp),
       * following them on the palm side. The outer edges keep fixed handles. */
      HsVec3 ring = hs_fetch_point(h, i, 0), ring_b = hs_fetch_point(hb, i, 3);
      HsVec3 row2 = hs_palm_row2(h, hb, i, ratio, 0), row2_b = hs_palm_row2(h, hb, i, ratio, 1);
      if (i == 0 || i == 3) {
        row2 = hs_add(web[wk], web_handle[0][wk]);
        row2_b = hs_add(web[wk], web_handle[1][wk]);
      }
      if ((i == 0 || i == 3) && wk > 0 && wk < 4) {
        /* Palm side between two fingers: follow the two fingers' bottom rows as they bend
         * (their mean), or the web folds when one finger bends alone. */
        HS_GLOBAL const float* left = out + (wk * HS_PATCHES_PER_CHAIN + 2) * stride;
        HS_GLOBAL const float* right = out + ((wk + 1) * HS_PATCHES_PER_CHAIN + 2) * stride;
        row2_b = hs_scale(hs_add(hs_palm_row2(left, left + stride, 2, ratio, 1),
                                 hs_palm_row2(right, right + stride, 1, ratio, 1)),
                          0.5f);
      }
      for (j = 0; j < 2; ++j) {
        hs_store_point(back, i, j, hs_hand_point(sk, rig->palm_rows[k][j][i]), 1.0f);
        hs_store_point(front, i, 3 - j, hs_hand_point(sk, rig->palm_rows[4 + k][j][i]), 1.0f);
      }
      hs_store_point(back, i, 2, row2, 1.0f);
      hs_store_point(back, i, 3, ring, 1.0f);
      hs_store_point(front, i, 1, row2_b, 1.0f);
      hs_store_point(front, i, 0, ring_b, 1.0f);
    }
  }
  /* Proximal palm row, forearm and end dome: rigid (written first: the collar reads them). */
  for (m = 0; m < HS_NUM_RIGID; ++m) {
    HS_GLOBAL float* patch = out + (HS_PALM_PROX_BACK + m) * stride;
    for (i = 0; i < HS_CTRL_PER_PATCH; ++i)
      hs_store_point(patch, i / 4, i % 4, hs_hand_point(sk, rig->rigid[m][i]), 1.0f);
  }
  /* The thumb's collar: rows 2-3 the thumb metacarpal's end rows (the ball ring at the MCP) cut
   * at u = 1/2 into two halves (de Casteljau: the same curves), row 0 of each half the lens
   * (the radial sides of the proximal and distal index columns), row 1 its handle. */
  {
    HS_GLOBAL const float* tu = out + 2 * stride;
    HS_GLOBAL const float* tb = tu + stride;
    HsVec3 ring[4], ring_b[4], row2[4], row2_b[4];
    HsVec3 ring7[7], ring7_b[7], row27[7], row27_b[7];
    int h;
    for (i = 0; i < 4; ++i) {
      /* Row 2: the ring's handle, shortened at the two side points (still collinear with the
       * thumb's proximal row 1, so G1), where the collar turns toward the lens corners. */
      float lambda = (i == 0 || i == 3) ? HS_COLLAR_SIDE_HANDLE : 1.0f;
      ring[i] = hs_fetch_point(tu, i, 3);
      ring_b[i] = hs_fetch_point(tb, i, 0);
      row2[i] = hs_add(ring[i], hs_scale(hs_sub(hs_fetch_point(tu, i, 2), ring[i]), lambda));
      row2_b[i] = hs_add(ring_b[i], hs_scale(hs_sub(hs_fetch_point(tb, i, 1), ring_b[i]), lambda));
    }
    hs_split_cubic(ring, ring7);
    hs_split_cubic(ring_b, ring7_b);
    hs_split_cubic(row2, row27);
    hs_split_cubic(row2_b, row27_b);
    for (h = 0; h < 2; ++h) {
      HS_GLOBAL float* cu = out + (HS_COLLAR + 2 * h) * stride;
      HS_GLOBAL float* cb = cu + stride;
      HS_GLOBAL const float* back0 = out + (h ? HS_PALM_BACK : HS_PALM_PROX_BACK) * stride;
      HS_GLOBAL const float* front0 = out + (h ? HS_PALM_FRONT : HS_PALM_PROX_FRONT) * stride;
      for (i = 0; i < 4; ++i) {
        int col = 3 * h + i;
        /* Row 1: a third of the way from the lens to row 2, pushed out by the profile's bulge
         * (the same at the corners both halves share). */
        HsVec3 lens = hs_fetch_point(back0, 0, i);
        HsVec3 lens_b = hs_fetch_point(front0, 0, 3 - i);
        HsVec3 chord = hs_sub(row27[col], lens), chord_b = hs_sub(row27_b[col], lens_b);
        HsVec3 bulge = hs_hand_vector(sk, rig->collar_handle[0][col]);
        HsVec3 bulge_b = hs_hand_vector(sk, rig->collar_handle[1][col]);
        /* The bulge's backward part along the chord, mirrored forward (see above): the same at
         * the corners both halves or both sheets share (same inputs). */
        float back = hs_dot(bulge, chord) / hs_dot(chord, chord);
        float back_b = hs_dot(bulge_b, chord_b) / hs_dot(chord_b, chord_b);
        if (back < 0.0f) bulge = hs_sub(bulge, hs_scale(chord, 2.0f * back));
        if (back_b < 0.0f) bulge_b = hs_sub(bulge_b, hs_scale(chord_b, 2.0f * back_b));
        HsVec3 row1 = hs_add(hs_add(lens, hs_scale(chord, 1.0f / 3.0f)), bulge);
        HsVec3 row1_b = hs_add(hs_add(lens_b, hs_scale(chord_b, 1.0f / 3.0f)), bulge_b);
        if (i == 1 || i == 2) {
          /* Lean out of the sheet across the lens (toward G1 with it), so that the collar never
           * leaves the lens into the palm, wherever the thumb is. */
          row1 = hs_add(row1, hs_scale(hs_sub(lens, hs_fetch_point(back0, 1, i)), HS_COLLAR_LEAN));
          row1_b = hs_add(
              row1_b, hs_scale(hs_sub(lens_b, hs_fetch_point(front0, 1, 3 - i)), HS_COLLAR_LEAN));
        }
        hs_store_point(cu, i, 0, lens, 1.0f);
        hs_store_point(cu, i, 1, row1, 1.0f);
        hs_store_point(cu, i, 2, row27[col], 1.0f);
        hs_store_point(cu, i, 3, ring7[col], 1.0f);
        hs_store_point(cb, i, 3, lens_b, 1.0f);
        hs_store_point(cb, i, 2, row1_b, 1.0f);
        hs_store_point(cb, i, 1, row27_b[col], 1.0f);
        hs_store_point(cb, i, 0, ring7_b[col], 1.0f);
      }
    }
  }
  /* The thumb's proximal and distal bones and tip cap, cut like the collar's ring (the two
   * halves meet the collar's halves sample for sample). */
  for (m = 0; m < 6; ++m) {
    HS_GLOBAL float* patch = out + (4 + m) * stride;
    hs_split_patch_u(patch, out + (HS_THUMB_HALVES + m) * stride, patch);
  }
}

/*
 * All control nets of one pose. out: HS_NUM_PATCHES * 16 * 4 floats.
 * Per chain: bone patches unjoined (MODEL section 4, and section 7 for the thumb, which is the
 * same formula in its own frame), then the joins of MODEL section 6 between consecutive bones
 * (back: the shared row is the midpoint of H1[i][2] and H2[i][1], which makes the three points
 * collinear -> C1; palm side: one shared boundary row on the palm side of the joint -> C0 with
 * a crease), then the caps.
 */
HS_FN void hs_control_net(HS_RIG const HsRig* rig, const HS_PRIVATE HsSkeleton* sk,
                          HS_GLOBAL float* out) {
  int c, b, i, j;
  for (c = 0; c < HS_NUM_CHAINS; ++c) {
    HS_GLOBAL float* chain = out + c * HS_PATCHES_PER_CHAIN * HS_CTRL_PER_PATCH * 4;
    HS_RIG const float* weight = rig->section_weight[c];
    /* Unjoined upper patches. */
    for (b = 0; b < HS_BONES_PER_CHAIN; ++b) {
      HsBone bone = sk->bone[c * HS_BONES_PER_CHAIN + b];
      HS_GLOBAL float* upper = chain + (2 * b) * HS_CTRL_PER_PATCH * 4;
      for (i = 0; i < 4; ++i)
        for (j = 0; j < 4; ++j)
          hs_store_point(upper, i, j,
                         hs_upper_point(bone, rig->half_width[c][b], rig->half_height[c][b], i, j),
                         weight[i]);
    }
    if (rig->joint_rule == HS_JOINT_BALL)
      hs_join_ball(rig, sk, c, chain, weight);
    else
      hs_join_paper(sk, c, chain, weight);
    /* Caps: fingertip on the distal bone's end row, wrist dome on the fixed bone's start row. */
    {
      HsBone tip = sk->bone[c * HS_BONES_PER_CHAIN + 3];
      HsBone fixed = sk->bone[c * HS_BONES_PER_CHAIN];
      HsVec3 tip_point = hs_tip_centre(sk, c);
      HS_GLOBAL float* tip_cap = chain + HS_PATCH_TIP_CAP * HS_CTRL_PER_PATCH * 4;
      HS_GLOBAL float* wrist_cap = chain + HS_PATCH_WRIST_CAP * HS_CTRL_PER_PATCH * 4;
      HS_GLOBAL float* distal = chain + 6 * HS_CTRL_PER_PATCH * 4;
      float pad = rig->tip_pad[c];
      if (pad > 0.0f) hs_tip_pad(distal, tip, pad, weight);
      hs_cap_upper(tip_cap, distal, 3, 0, tip_point, tip.d, rig->tip_cap[c], weight);
      if (pad > 0.0f) /* row 1 of the dome continues the pad's slope (G1 across the tip ring) */
        for (i = 0; i < 4; i += 3)
          hs_store_point(
              tip_cap, i, 1,
              hs_add(hs_fetch_point(tip_cap, i, 1),
                     hs_scale(tip.n, 0.5f * pad * 3.0f * HS_KAPPA * rig->tip_cap[c] / tip.length)),
              weight[i]);
      hs_reflect_bottom(tip_cap + HS_CTRL_PER_PATCH * 4, tip_cap, weight);
      hs_cap_upper(wrist_cap, chain, 0, 1, fixed.start, hs_scale(fixed.d, -1.0f), rig->wrist_cap[c],
                   weight);
      hs_reflect_bottom(wrist_cap + HS_CTRL_PER_PATCH * 4, wrist_cap, weight);
    }
  }
  if (rig->palm_rule == HS_PALM_SHEET) {
    hs_palm_sheet(rig, sk, out);
  } else {
    /* No palm sheet: its slots are not evaluated, but keep the buffer deterministic. */
    for (i = HS_PALM_BACK * HS_CTRL_PER_PATCH * 4; i < HS_NUM_PATCHES * HS_CTRL_PER_PATCH * 4; ++i)
      out[i] = 0.0f;
  }
}

/* ---- Rational bicubic evaluation (MODEL section 3: one-span clamped NURBS = rational Bezier)
 */

/* Symmetric sum: reversing the order of the terms gives the same bits (IEEE addition is
 * commutative), so a boundary shared by two patches that run it in opposite directions
 * evaluates bit-identically. */
HS_FN float hs_sum4(float t0, float t1, float t2, float t3) {
  return (t0 + t3) + (t1 + t2);
}

/* Homogeneous 4-vector (w x, w y, w z, w) as plain floats (OpenCL float4 would not compile as
 * C++; PoCL vectorizes across work-items anyway). */
typedef struct HsHom {
  float x, y, z, w;
} HsHom;

/* b0..b3: the four basis values at one parameter. */
HS_FN HsHom hs_combine4(float b0, float b1, float b2, float b3, HsHom a, HsHom b, HsHom c,
                        HsHom d) {
  HsHom r;
  r.x = hs_sum4(b0 * a.x, b1 * b.x, b2 * c.x, b3 * d.x);
  r.y = hs_sum4(b0 * a.y, b1 * b.y, b2 * c.y, b3 * d.y);
  r.z = hs_sum4(b0 * a.z, b1 * b.z, b2 * c.z, b3 * d.z);
  r.w = hs_sum4(b0 * a.w, b1 * b.w, b2 * c.w, b3 * d.w);
  return r;
}
/* The same for the x y z of homogeneous points whose weights are all 1. */
HS_FN HsVec3 hs_combine3(float b0, float b1, float b2, float b3, HsHom a, HsHom b, HsHom c,
                         HsHom d) {
  return hs_v3(hs_sum4(b0 * a.x, b1 * b.x, b2 * c.x, b3 * d.x),
               hs_sum4(b0 * a.y, b1 * b.y, b2 * c.y, b3 * d.y),
               hs_sum4(b0 * a.z, b1 * b.z, b2 * c.z, b3 * d.z));
}

/* tab: a basis table column (see hs_basis_table), g = T + 1 its stride. */
#define HS_COMBINE(tab, g, a, b, c, d)                                                             \
  hs_combine4((tab)[0], (tab)[g], (tab)[2 * (g)], (tab)[3 * (g)], a, b, c, d)

/* Basis table for a grid of T+1 samples: B_j(k/T) Bernstein values at [j * (T+1) + k] and
 * their derivatives dB likewise (j-major, so a loop over k reads each table with unit stride).
 * Built from both ends so that B_j((T-k)/T) == B_{3-j}(k/T) and dB_j((T-k)/T) ==
 * -dB_{3-j}(k/T) bit for bit (see hs_sum4). Out: (T+1)*4 floats each. */
HS_FN void hs_basis_table(int tess, HS_PRIVATE float* basis, HS_PRIVATE float* dbasis) {
  int k, j;
  for (k = 0; 2 * k <= tess; ++k) {
    float t = (float)k / (float)tess, s = 1.0f - t;
    float b[4], db[4];
    b[0] = s * s * s;
    b[1] = 3.0f * t * s * s;
    b[2] = 3.0f * t * t * s;
    b[3] = t * t * t;
    db[0] = -3.0f * s * s;
    db[1] = 3.0f * s * s - 6.0f * t * s;
    db[2] = 6.0f * t * s - 3.0f * t * t;
    db[3] = 3.0f * t * t;
    for (j = 0; j < 4; ++j) {
      basis[j * (tess + 1) + k] = b[j];
      dbasis[j * (tess + 1) + k] = db[j];
      basis[(3 - j) * (tess + 1) + tess - k] = b[j];
      dbasis[(3 - j) * (tess + 1) + tess - k] = -db[j];
    }
  }
}

/* Sample k of a row: the position and the normalized normal. + 0.0f turns -0 into +0 so equal
 * positions are equal bit for bit. */
HS_FN void hs_store_sample(HS_GLOBAL float* HS_RESTRICT pos, HS_GLOBAL float* HS_RESTRICT nrm,
                           int k, HsVec3 p, HsVec3 n) {
  float inv_len = 1.0f / sqrt(hs_dot(n, n));
  pos[k * 3 + 0] = p.x + 0.0f;
  pos[k * 3 + 1] = p.y + 0.0f;
  pos[k * 3 + 2] = p.z + 0.0f;
  nrm[k * 3 + 0] = n.x * inv_len;
  nrm[k * 3 + 1] = n.y * inv_len;
  nrm[k * 3 + 2] = n.z * inv_len;
}

/*
 * Evaluate one grid row v = vrow/T of a patch at u = k/T, k = 0..T: positions (mm) and unit
 * normals d/du x d/dv, which point out of the hand by the patch orientation conventions above.
 * ctrl: 16 x (x,y,z,w). basis/dbasis: tables from hs_basis_table. pos/nrm: (T+1)*3 floats.
 * A row where the patch collapses to a point (cap apex) gets that point exactly and the
 * limit normal: there d/du vanishes, d/du(u, v +- eps) ~ +-eps d2/dudv, so the normal is
 * +-(d2/dudv x d/dv).
 */
HS_FN void hs_eval_patch_row(HS_GLOBAL const float* HS_RESTRICT ctrl, int tess, int vrow,
                             int collapse, HS_BASIS const float* HS_RESTRICT basis,
                             HS_BASIS const float* HS_RESTRICT dbasis,
                             HS_GLOBAL float* HS_RESTRICT pos, HS_GLOBAL float* HS_RESTRICT nrm) {
  int i, k;
  HsHom r[4], rv[4];
  const int g = tess + 1;
  HS_BASIS const float* bv = basis + vrow;
  HS_BASIS const float* dbv = dbasis + vrow;
  int degenerate =
      (collapse == HS_COLLAPSE_V0 && vrow == 0) || (collapse == HS_COLLAPSE_V1 && vrow == tess);
  /* v-contraction once per row, reused for every u (row-wise evaluation). */
  for (i = 0; i < 4; ++i) {
    HsHom h[4];
    int j;
    for (j = 0; j < 4; ++j) {
      HS_GLOBAL const float* q = ctrl + (i * 4 + j) * 4;
      h[j].x = q[0] * q[3];
      h[j].y = q[1] * q[3];
      h[j].z = q[2] * q[3];
      h[j].w = q[3];
    }
    r[i] = HS_COMBINE(bv, g, h[0], h[1], h[2], h[3]);
    rv[i] = HS_COMBINE(dbv, g, h[0], h[1], h[2], h[3]);
  }
  /* Regular samples: no branch in this loop, unit-stride table columns, so it vectorizes
   * along u. */
  HS_BASIS const float* b0 = basis;
  HS_BASIS const float* b1 = basis + g;
  HS_BASIS const float* b2 = basis + 2 * g;
  HS_BASIS const float* b3 = basis + 3 * g;
  HS_BASIS const float* d0 = dbasis;
  HS_BASIS const float* d1 = dbasis + g;
  HS_BASIS const float* d2 = dbasis + 2 * g;
  HS_BASIS const float* d3 = dbasis + 3 * g;
  HsHom r0 = r[0], r1 = r[1], r2 = r[2], r3 = r[3];
  HsHom rv0 = rv[0], rv1 = rv[1], rv2 = rv[2], rv3 = rv[3];
  /* All weights 1 (MODEL section 3, both bundled profiles): a polynomial Bezier patch, W = 1,
   * and the quotient rule drops out (a quarter fewer operations per sample). */
  int polynomial = 1;
  for (i = 0; i < HS_CTRL_PER_PATCH; ++i) polynomial &= ctrl[i * 4 + 3] == 1.0f;
  if (polynomial) {
    for (k = 0; k <= tess; ++k) {
      HsVec3 p = hs_combine3(b0[k], b1[k], b2[k], b3[k], r0, r1, r2, r3);
      HsVec3 pu = hs_combine3(d0[k], d1[k], d2[k], d3[k], r0, r1, r2, r3);
      HsVec3 pv = hs_combine3(b0[k], b1[k], b2[k], b3[k], rv0, rv1, rv2, rv3);
      hs_store_sample(pos, nrm, k, p, hs_cross(pu, pv));
    }
  }
  for (k = 0; k <= tess && !polynomial; ++k) {
    HsHom s = hs_combine4(b0[k], b1[k], b2[k], b3[k], r0, r1, r2, r3);
    HsHom su = hs_combine4(d0[k], d1[k], d2[k], d3[k], r0, r1, r2, r3);
    HsHom sv = hs_combine4(b0[k], b1[k], b2[k], b3[k], rv0, rv1, rv2, rv3);
    float inv_w = 1.0f / s.w;
    HsVec3 p = hs_v3(s.x * inv_w, s.y * inv_w, s.z * inv_w);
    /* Derivatives of the rational surface: P_u = (A_u - P W_u) / W (positive factor dropped). */
    HsVec3 pu = hs_sub(hs_v3(su.x, su.y, su.z), hs_scale(p, su.w));
    HsVec3 pv = hs_sub(hs_v3(sv.x, sv.y, sv.z), hs_scale(p, sv.w));
    hs_store_sample(pos, nrm, k, p, hs_cross(pu, pv));
  }
  if (!degenerate) return;
  /* Collapsed row (cap apex): the point itself and the limit normal. With P_u = 0 on the row,
   * P_uv ~ A_uv W + A_u W_v - A_v W_u - A W_uv (over W^2). */
  for (k = 0; k <= tess; ++k) {
    HS_BASIS const float* bu = basis + k;
    HS_BASIS const float* dbu = dbasis + k;
    HsHom s = HS_COMBINE(bu, g, r[0], r[1], r[2], r[3]);
    HsHom su = HS_COMBINE(dbu, g, r[0], r[1], r[2], r[3]);
    HsHom sv = HS_COMBINE(bu, g, rv[0], rv[1], rv[2], rv[3]);
    HsHom suv = HS_COMBINE(dbu, g, rv[0], rv[1], rv[2], rv[3]);
    HS_GLOBAL const float* apex = ctrl + (vrow == 0 ? 0 : 3) * 4;
    HsVec3 p = hs_v3(apex[0], apex[1], apex[2]);
    HsVec3 a = hs_v3(s.x, s.y, s.z), au = hs_v3(su.x, su.y, su.z);
    HsVec3 av = hs_v3(sv.x, sv.y, sv.z), auv = hs_v3(suv.x, suv.y, suv.z);
    HsVec3 pv = hs_sub(av, hs_scale(hs_scale(a, 1.0f / s.w), sv.w));
    HsVec3 puv = hs_sub(hs_add(hs_scale(auv, s.w), hs_scale(au, sv.w)),
                        hs_add(hs_scale(av, su.w), hs_scale(a, suv.w)));
    HsVec3 n = hs_normalize(hs_cross(puv, pv));
    if (collapse == HS_COLLAPSE_V1) n = hs_scale(n, -1.0f);
    pos[k * 3 + 0] = p.x + 0.0f;
    pos[k * 3 + 1] = p.y + 0.0f;
    pos[k * 3 + 2] = p.z + 0.0f;
    nrm[k * 3 + 0] = n.x;
    nrm[k * 3 + 1] = n.y;
    nrm[k * 3 + 2] = n.z;
  }
}

#endif /* HANDSYNTH_KERNELS_HAND_MODEL_H */
