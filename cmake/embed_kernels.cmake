# Writes OUT: one raw string literal per kernel source in KERNEL_FILES (paths relative to the
# source root, the list CMakeLists.txt keeps), named after the file
# (hand_model.h -> kSource_hand_model_h).
set(text "// Generated from kernels/ by cmake/embed_kernels.cmake. Do not edit.\n#pragma once\n")
foreach(src IN LISTS KERNEL_FILES)
  get_filename_component(name "${src}" NAME)
  string(MAKE_C_IDENTIFIER "${name}" id)
  file(READ "${src}" body)
  string(APPEND text "static const char kSource_${id}[] = R\"HSKERNEL(${body})HSKERNEL\";\n")
endforeach()
file(WRITE "${OUT}.tmp" "${text}")
file(RENAME "${OUT}.tmp" "${OUT}")
