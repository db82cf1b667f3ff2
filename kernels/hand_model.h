/*
 * handsynth: the hand model's math, written once.
 *
 * C-subset headers that compile both as C++ (the oneTBB and serial paths include this header)
 * and as OpenCL C (the PoCL path concatenates the modules' text in front of its kernel source).
 * The modules, in order (each uses only those before it):
 *   hs_platform.h     address-space and inlining macros, hs_cos / hs_sin
 *   hs_vec.h          vector algebra, frames, rotations
 *   hs_layout.h       counts, control-net slots and the named slot helpers, point storage
 *   hs_rig.h          the hand profile as the kernels see it (HsRig)
 *   hs_skeleton.h     forward kinematics: pose vector -> 21 joints + a frame per bone
 *                     (hs_skeleton)
 *   hs_chain_nets.h   the paper's control nets, joins, thumb, and our caps (hs_chain_net)
 *   hs_palm_sheet.h   our palm sheet and the thumb's collar (hs_palm_sheet)
 *   hs_control_net.h  all nets of one pose (hs_control_net)
 *   hs_eval.h         rational bicubic evaluation on a fixed (u,v) grid with normals
 *                     (hs_basis_table, hs_eval_patch_row)
 * The one list of that order is HANDSYNTH_KERNEL_FILES in CMakeLists.txt (the OpenCL program
 * is the modules' concatenation in its order, then kernels/hand_model.cl); the includes below
 * repeat it for C++, and tests/unit/test_layers.cpp checks that the two agree. The modules include
 * nothing themselves (the OpenCL program is built from strings, where #include does not
 * resolve): include this header, never a module alone.
 *
 * Equation and section numbers refer to ../shared/paper/MODEL.md ("MODEL").
 * Units: millimetres; angles in radians (files carry degrees, the host converts).
 * Conventions: right hand, wrist point 0 at the origin, fingers toward -z, back of the hand
 * toward +y. Positive flexion bends toward the palm (-y): the paper's alpha = -flexion.
 *
 * Rules for the modules: no C++ features (no references, templates, namespaces, overloads of
 * our own), float only, every pointer parameter carries an address-space macro.
 */
#ifndef HANDSYNTH_KERNELS_HAND_MODEL_H
#define HANDSYNTH_KERNELS_HAND_MODEL_H

#ifndef __OPENCL_VERSION__
/* The order matters (not sorted). */
/* clang-format off */
#include "kernels/hs_platform.h"
#include "kernels/hs_vec.h"
#include "kernels/hs_layout.h"
#include "kernels/hs_rig.h"
#include "kernels/hs_skeleton.h"
#include "kernels/hs_chain_nets.h"
#include "kernels/hs_palm_sheet.h"
#include "kernels/hs_control_net.h"
#include "kernels/hs_eval.h"
/* clang-format on */
#endif

#endif /* HANDSYNTH_KERNELS_HAND_MODEL_H */
