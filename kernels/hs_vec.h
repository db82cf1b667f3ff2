/*
 * handsynth kernel module: small vector algebra in float (3-vectors, frames, rotations), by
 * value and without operators, so that the same text compiles as C++ and as OpenCL C.
 * Needs hs_platform.h.
 */
#ifndef HANDSYNTH_KERNELS_HS_VEC_H
#define HANDSYNTH_KERNELS_HS_VEC_H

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

/* A kinematic frame: e the flexion axis, n the abduction axis, d along the bone (HsRig.rest_*). */
typedef struct HsFrame {
  HsVec3 e, n, d;
} HsFrame;

/* The frame turned by angle (radians) about the unit axis, right-handed. */
HS_FN HsFrame hs_frame_rotate(HsFrame f, HsVec3 axis, float angle) {
  HsFrame r;
  r.e = hs_rotate(f.e, axis, angle);
  r.n = hs_rotate(f.n, axis, angle);
  r.d = hs_rotate(f.d, axis, angle);
  return r;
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

#endif /* HANDSYNTH_KERNELS_HS_VEC_H */
