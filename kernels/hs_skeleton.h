/*
 * handsynth kernel module: the skeleton (MODEL section 2). Forward kinematics from the pose
 * vector to the 21 joints and a patch frame per bone, and the posed hand frame that carries
 * the rig's hand-coordinate geometry (palm sheet, forearm).
 * Needs hs_vec.h, hs_layout.h, hs_rig.h.
 */
#ifndef HANDSYNTH_KERNELS_HS_SKELETON_H
#define HANDSYNTH_KERNELS_HS_SKELETON_H

/* One bone: start point, patch frame (unit d along the bone, n dorsal, e = d x n), length. */
typedef struct HsBone {
  HsVec3 start, d, n, e;
  float length;
} HsBone;

typedef struct HsSkeleton {
  HsVec3 joint[HS_NUM_JOINTS];
  HsBone bone[HS_NUM_BONES];             /* bone b of chain c at hs_bone_index(c, b) */
  HsVec3 origin, axis_x, axis_y, axis_z; /* the hand frame after the global motion */
} HsSkeleton;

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
    HS_PRIVATE HsBone* fixed = &sk->bone[hs_bone_index(c, 0)];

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
    /* The chain's DOFs q: root flexion, root abduction, then the flexions of bones 2 and 3. */
    k = hs_frame_rotate(k, k.n, rig->abd_sign[c] * q[1]);
    p = root;
    sk->joint[j0] = root;
    for (b = 1; b < HS_BONES_PER_CHAIN; ++b) {
      float flex = q[b == 1 ? 0 : b];
      k = hs_frame_rotate(k, hs_scale(k.e, -1.0f), flex);
      hs_set_bone(&sk->bone[hs_bone_index(c, b)], p, k, rig->length[c][b - 1], rc, rs);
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

/* A vector and a point given in hand coordinates, in the posed hand frame. */
HS_FN HsVec3 hs_hand_vector(const HS_PRIVATE HsSkeleton* sk, HS_RIG const float* v) {
  return hs_add(hs_add(hs_scale(sk->axis_x, v[0]), hs_scale(sk->axis_y, v[1])),
                hs_scale(sk->axis_z, v[2]));
}
HS_FN HsVec3 hs_hand_point(const HS_PRIVATE HsSkeleton* sk, HS_RIG const float* p) {
  return hs_add(sk->origin, hs_hand_vector(sk, p));
}

#endif /* HANDSYNTH_KERNELS_HS_SKELETON_H */
