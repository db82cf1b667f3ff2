/*
 * handsynth kernel module: the platform layer. One text for two compilers: the address-space
 * and inlining macros every pointer parameter and function carries (empty or C++ spellings in
 * the C++ build, OpenCL qualifiers in the OpenCL build), and the angle functions both back ends
 * share. First of the modules: every later one uses these macros.
 */
#ifndef HANDSYNTH_KERNELS_HS_PLATFORM_H
#define HANDSYNTH_KERNELS_HS_PLATFORM_H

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

#endif /* HANDSYNTH_KERNELS_HS_PLATFORM_H */
