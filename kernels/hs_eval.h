/*
 * handsynth kernel module: rational bicubic evaluation (MODEL section 3: a one-span clamped
 * NURBS patch is a rational Bezier patch). Bernstein tables for a fixed (u, v) grid, and one
 * grid row of a patch at a time: positions and unit normals, bit-identical along boundaries
 * that two patches share.
 * Needs hs_vec.h, hs_layout.h.
 */
#ifndef HANDSYNTH_KERNELS_HS_EVAL_H
#define HANDSYNTH_KERNELS_HS_EVAL_H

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
 * normals d/du x d/dv, which point out of the hand by the orientation conventions of
 * hs_chain_nets.h. ctrl: one patch, 16 x (x,y,z,w) (hs_point_floats). basis/dbasis: tables
 * from hs_basis_table. pos/nrm: (T+1)*3 floats.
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
      HS_GLOBAL const float* q = ctrl + hs_point_floats(i, j);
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
  for (i = 0; i < HS_CTRL_PER_PATCH; ++i)
    polynomial &= ctrl[i * HS_FLOATS_PER_CTRL_POINT + 3] == 1.0f;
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
    HS_GLOBAL const float* apex = ctrl + hs_point_floats(0, vrow == 0 ? 0 : 3); /* [0][j] */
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

#endif /* HANDSYNTH_KERNELS_HS_EVAL_H */
