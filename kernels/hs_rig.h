/*
 * handsynth kernel module: the hand profile as the kernels see it (HsRig: flat floats, the
 * same layout in C++ and OpenCL C; the host fills it once per profile or per shaped hand,
 * host/model/profile.cpp and host/model/palm.cpp) and the rule constants it carries.
 * Needs hs_layout.h.
 */
#ifndef HANDSYNTH_KERNELS_HS_RIG_H
#define HANDSYNTH_KERNELS_HS_RIG_H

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
                                     [0] dorsal, [1] palmar; used once, in the rest pose */
  float collar_row1[2][7][3];     /* the collar's row 1, rigid ([0] dorsal, [1] palmar sheet;
                                     7 columns over the two halves): the thenar's flesh on the
                                     palm, which the thumb does not carry */
  float collar_rigid;             /* 1: row 1 is collar_row1; 0: the rest-pose rule (the host
                                     builds collar_row1 with it) */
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

#endif /* HANDSYNTH_KERNELS_HS_RIG_H */
