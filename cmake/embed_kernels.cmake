# Writes OUT: one raw string literal per kernel source in KERNEL_FILES (paths relative to the
# source root, the list CMakeLists.txt keeps), named after the file
# (hs_vec.h -> kSource_hs_vec_h), and kKernelSources, all of them in the list's order: the
# OpenCL program is their concatenation.
set(text "// Generated from kernels/ by cmake/embed_kernels.cmake. Do not edit.\n#pragma once\n")
set(ids "")
foreach(src IN LISTS KERNEL_FILES)
  get_filename_component(name "${src}" NAME)
  string(MAKE_C_IDENTIFIER "${name}" id)
  file(READ "${src}" body)
  string(APPEND text "static const char kSource_${id}[] = R\"HSKERNEL(${body})HSKERNEL\";\n")
  list(APPEND ids "kSource_${id}")
endforeach()
list(JOIN ids ",\n    " id_list)
string(APPEND text "// The kernel sources in the order of HANDSYNTH_KERNEL_FILES.\n"
       "static const char* const kKernelSources[] = {\n    ${id_list}};\n")
file(WRITE "${OUT}.tmp" "${text}")
file(RENAME "${OUT}.tmp" "${OUT}")
