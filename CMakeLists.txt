cmake_minimum_required(VERSION 3.20)
project(handsynth VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HANDSYNTH_WITH_TESTS "Build the GoogleTest suite" ON)
option(HANDSYNTH_WITH_BENCH "Build the Google Benchmark suite" ON)
option(HANDSYNTH_NATIVE "Compile for the build machine's CPU (-march=native)" ON)
option(HANDSYNTH_WITH_OPENCL "Build the OpenCL evaluator (PoCL); OFF builds the oneTBB-only program" ON)
# The Python module (python/), built when pybind11 and Python 3 are found.
option(HANDSYNTH_WITH_PYTHON "Build the Python module when pybind11 is found" ON)
include(GNUInstallDirs)
# Where `cmake --install` puts the module, relative to the prefix. Empty: where Debian's
# python3 imports from for that prefix, decided when installing (the prefix may be given
# then): lib/python3/dist-packages under a prefix ending in /usr (the .deb),
# lib/python3.X/dist-packages under any other (/usr/local: on Debian's sys.path).
set(HANDSYNTH_PYTHON_INSTALL_DIR "" CACHE STRING
    "Install directory of the Python package handsynth, relative to the prefix (empty: Debian's python3 layout for the prefix)")
# A cache from before the automatic layout holds its old default: automatic now.
if(NOT DEFINED CACHE{HANDSYNTH_PYTHON_LAYOUT_AUTO} AND
   HANDSYNTH_PYTHON_INSTALL_DIR STREQUAL "lib/python3/dist-packages")
  set_property(CACHE HANDSYNTH_PYTHON_INSTALL_DIR PROPERTY VALUE "")
endif()
set(HANDSYNTH_PYTHON_LAYOUT_AUTO ON CACHE INTERNAL "")
if(HANDSYNTH_PYTHON_INSTALL_DIR)
  set(HANDSYNTH_PYTHON_LAYOUT_DIR "${HANDSYNTH_PYTHON_INSTALL_DIR}")
else()
  set(HANDSYNTH_PYTHON_LAYOUT_DIR "lib/python3/dist-packages") # the same depth as python3.X
endif()
set(HANDSYNTH_DATA_INSTALL_DIR "${CMAKE_INSTALL_DATADIR}/handsynth")
# Sanitizers for the whole build (e.g. "address,undefined" or "thread"), and the
# libFuzzer targets of the input readers (clang; tests/fuzz, run by .ci/fuzz).
set(HANDSYNTH_SANITIZE "" CACHE STRING "Build everything with -fsanitize=<list> (empty: none)")
option(HANDSYNTH_FUZZ "Build the libFuzzer targets (clang; implies address,undefined)" OFF)

add_compile_options(-Wall -Wextra)
# The floating-point flags the outputs' bytes depend on, carried by every target that compiles
# or links the kernel math (through handsynth_core). Determinism: no FMA contraction, so the
# same expression gives the same bits in every inlined copy (shared patch boundaries must
# evaluate bit-identically). -fno-math-errno: sqrt without an errno branch, so the evaluation
# loops vectorize.
add_library(handsynth_fp INTERFACE)
target_compile_options(handsynth_fp INTERFACE -ffp-contract=off -fno-math-errno)
if(HANDSYNTH_NATIVE)
  add_compile_options(-march=native)
endif()
if(HANDSYNTH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HANDSYNTH_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
elseif(HANDSYNTH_SANITIZE)
  add_compile_options(-fsanitize=${HANDSYNTH_SANITIZE} -fno-omit-frame-pointer)
  if(HANDSYNTH_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
  add_link_options(-fsanitize=${HANDSYNTH_SANITIZE})
endif()

find_package(TBB REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
if(HANDSYNTH_WITH_OPENCL)
  find_package(OpenCL REQUIRED)
  message(STATUS "handsynth: OpenCL evaluator ON (OpenCL ${OpenCL_VERSION_STRING})")
else()
  message(STATUS "handsynth: OpenCL evaluator OFF (oneTBB and serial only)")
endif()
message(STATUS "handsynth: TBB ${TBB_VERSION}, OpenEXR ${OpenEXR_VERSION}")

# The one list of kernel sources, in order: the modules of the math (C++ includes them, in this
# order, through the umbrella kernels/hand_model.h; tests/unit/test_layers.cpp checks that the
# orders agree), then the .cl file's OpenCL entry points. The OpenCL program is their
# concatenation in this order; with OpenCL they travel inside the binary: a generated header of
# raw string literals, regenerated whenever a kernel file changes.
set(HANDSYNTH_KERNEL_FILES
  kernels/hs_platform.h
  kernels/hs_vec.h
  kernels/hs_layout.h
  kernels/hs_rig.h
  kernels/hs_skeleton.h
  kernels/hs_chain_nets.h
  kernels/hs_palm_sheet.h
  kernels/hs_control_net.h
  kernels/hs_eval.h
  kernels/hand_model.cl)

# host/ in stage folders; includes run one way (tests/unit/test_layers.cpp checks it):
# util <- model <- poses, eval, render <- io, sensor <- sinks <- job <- cli, bench, tests.
set(HANDSYNTH_HOST_SOURCES
  host/util/file_util.cpp
  host/util/json_text.cpp
  host/util/json_read.cpp
  host/util/npy.cpp
  host/util/data_dir.cpp
  host/model/dofs.cpp
  host/model/profile.cpp
  host/model/topology.cpp
  host/model/palm.cpp
  host/model/shape.cpp
  host/model/hand_side.cpp
  host/poses/file_pose_source.cpp
  host/poses/csv_pose_source.cpp
  host/poses/npy_pose_source.cpp
  host/poses/random_poses.cpp
  host/poses/sampler.cpp
  host/poses/array_pose_source.cpp
  host/eval/evaluator_factory.cpp
  host/eval/cl_fork.cpp
  host/eval/cpu_evaluators.cpp
  host/eval/posed_mesh.cpp
  host/render/camera.cpp
  host/render/keypoints.cpp
  host/render/mesh_audit.cpp
  host/render/penetration.cpp
  host/render/raster.cpp
  host/render/background.cpp
  host/render/scene_object.cpp
  host/render/arm.cpp
  host/sensor/sensor.cpp
  host/sensor/sensor_apply.cpp
  host/render/section.cpp
  host/render/preview.cpp
  host/render/sampled_cameras.cpp
  host/io/mesh_io.cpp
  host/io/exr_io.cpp
  host/io/png.cpp
  host/io/controlnet_json.cpp
  host/sinks/output_records.cpp
  host/sinks/sinks.cpp
  host/sinks/mesh_file_sinks.cpp
  host/sinks/npy_batch_sink.cpp
  host/sinks/controlnet_sink.cpp
  host/sinks/exr_sinks.cpp
  host/sinks/preview_sink.cpp
  host/sinks/png16_sink.cpp
  host/sinks/manifest_sink.cpp
  host/sinks/pose_annotations.cpp
  host/sinks/array_sink.cpp
  host/job/process.cpp
  host/job/progress.cpp
  host/job/pipeline.cpp
  host/job/assembly.cpp
  host/job/generate.cpp
  host/job/grasp.cpp
  host/job/two_hands.cpp
  host/job/sample.cpp
  host/job/interrupt.cpp
  host/job/run_dir.cpp
  host/job/run_spec.cpp
  host/job/merge.cpp
  host/job/synthesizer.cpp
)
add_library(handsynth_core STATIC ${HANDSYNTH_HOST_SOURCES} ${HANDSYNTH_KERNEL_FILES})
target_include_directories(handsynth_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(handsynth_core PUBLIC handsynth_fp TBB::tbb nlohmann_json::nlohmann_json
  OpenEXR::OpenEXR PNG::PNG)
# The bundled data: installed beside the program and the module (host/util/data_dir.h), the
# source tree's data/ for binaries inside this build tree only.
file(RELATIVE_PATH HANDSYNTH_DATA_FROM_BIN "/prefix/${CMAKE_INSTALL_BINDIR}"
     "/prefix/${HANDSYNTH_DATA_INSTALL_DIR}")
file(RELATIVE_PATH HANDSYNTH_DATA_FROM_PYTHON "/prefix/${HANDSYNTH_PYTHON_LAYOUT_DIR}/handsynth"
     "/prefix/${HANDSYNTH_DATA_INSTALL_DIR}")
target_compile_definitions(handsynth_core PUBLIC
  HANDSYNTH_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data" HANDSYNTH_VERSION="${PROJECT_VERSION}")
target_compile_definitions(handsynth_core PRIVATE
  HANDSYNTH_BUILD_DIR="${CMAKE_CURRENT_BINARY_DIR}"
  HANDSYNTH_DATA_FROM_BIN="${HANDSYNTH_DATA_FROM_BIN}"
  HANDSYNTH_DATA_FROM_PYTHON="${HANDSYNTH_DATA_FROM_PYTHON}")
target_link_libraries(handsynth_core PUBLIC ${CMAKE_DL_LIBS})

if(HANDSYNTH_WITH_OPENCL)
  set(HANDSYNTH_KERNEL_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/kernel_sources.h)
  add_custom_command(
    OUTPUT ${HANDSYNTH_KERNEL_HEADER}
    COMMAND ${CMAKE_COMMAND} -DOUT=${HANDSYNTH_KERNEL_HEADER}
            -DKERNEL_DIR=${CMAKE_CURRENT_SOURCE_DIR}/kernels
            "-DKERNEL_FILES=${HANDSYNTH_KERNEL_FILES}"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernels.cmake
    DEPENDS ${HANDSYNTH_KERNEL_FILES} cmake/embed_kernels.cmake
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "Embedding OpenCL kernel sources"
    VERBATIM)
  target_sources(handsynth_core PRIVATE host/eval/cl_evaluator.cpp ${HANDSYNTH_KERNEL_HEADER})
  target_include_directories(handsynth_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
  target_compile_definitions(handsynth_core PUBLIC HANDSYNTH_WITH_OPENCL=1
    CL_TARGET_OPENCL_VERSION=120)
  target_link_libraries(handsynth_core PUBLIC OpenCL::OpenCL)
else()
  target_sources(handsynth_core PRIVATE host/eval/cl_evaluator_none.cpp)
endif()

add_executable(handsynth cli/main.cpp)
target_link_libraries(handsynth PRIVATE handsynth_core CLI11::CLI11)

# The Python module: handsynth._handsynth beside the package's .py files in
# <build>/python/handsynth, so `PYTHONPATH=<build>/python` imports the build's copy. Debian's
# /usr/bin/python3 by default (a python3 earlier on PATH may lack numpy and torch).
set(HANDSYNTH_PYTHON_BUILT OFF)
if(HANDSYNTH_WITH_PYTHON)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3 COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 CONFIG QUIET)
  endif()
  if(Python_FOUND AND pybind11_FOUND)
    set(HANDSYNTH_PYTHON_BUILT ON)
    message(STATUS "handsynth: Python module ON (${Python_EXECUTABLE}, pybind11 ${pybind11_VERSION})")
    # The module is a shared object: the core compiled position-independent (same arithmetic:
    # outputs unchanged), without semantic interposition (calls stay inlinable).
    set_target_properties(handsynth_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_compile_options(handsynth_core PRIVATE -fno-semantic-interposition)
    # NO_EXTRAS: no LTO (GCC warns about its serial link step; the core is a static library
    # compiled without it anyway).
    pybind11_add_module(_handsynth NO_EXTRAS python/src/module.cpp python/src/bind_common.cpp
                        python/src/bind_io.cpp python/src/bind_model.cpp python/src/bind_runtime.cpp
                        python/src/bind_sampler.cpp python/src/bind_synthesizer.cpp)
    set_target_properties(_handsynth PROPERTIES CXX_VISIBILITY_PRESET hidden)
    target_link_libraries(_handsynth PRIVATE handsynth_core)
    set(HANDSYNTH_PYTHON_BUILD_DIR ${CMAKE_CURRENT_BINARY_DIR}/python)
    set_target_properties(_handsynth PROPERTIES
      LIBRARY_OUTPUT_DIRECTORY ${HANDSYNTH_PYTHON_BUILD_DIR}/handsynth)
    # The package's files: its modules, the bound module's stub and the PEP 561 marker.
    file(GLOB HANDSYNTH_PYTHON_FILES CONFIGURE_DEPENDS python/handsynth/*.py
         python/handsynth/*.pyi python/handsynth/py.typed)
    add_custom_target(handsynth_python ALL
      COMMAND ${CMAKE_COMMAND} -E make_directory ${HANDSYNTH_PYTHON_BUILD_DIR}/handsynth
      COMMAND ${CMAKE_COMMAND} -E copy_if_different ${HANDSYNTH_PYTHON_FILES}
              ${HANDSYNTH_PYTHON_BUILD_DIR}/handsynth
      DEPENDS ${HANDSYNTH_PYTHON_FILES}
      COMMENT "Copying the Python package")
    add_dependencies(_handsynth handsynth_python)
  else()
    message(STATUS "handsynth: Python module OFF (needs python3-dev and pybind11-dev)")
  endif()
endif()

if(HANDSYNTH_WITH_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  # tests/unit: one component per file, library calls only; tests/e2e: files whose tests run the
  # program or a whole run (docs/testing.md).
  file(GLOB HANDSYNTH_TEST_SOURCES CONFIGURE_DEPENDS tests/unit/*.cpp tests/e2e/*.cpp)
  if(NOT HANDSYNTH_WITH_OPENCL)
    list(FILTER HANDSYNTH_TEST_SOURCES EXCLUDE REGEX "test_backend_opencl\\.cpp$")
  endif()
  add_executable(handsynth_tests ${HANDSYNTH_TEST_SOURCES})
  target_link_libraries(handsynth_tests PRIVATE handsynth_core GTest::gtest GTest::gtest_main)
  target_compile_definitions(handsynth_tests PRIVATE
    HANDSYNTH_CLI="$<TARGET_FILE:handsynth>"
    HANDSYNTH_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(handsynth_tests handsynth)
  include(GoogleTest)
  gtest_discover_tests(handsynth_tests DISCOVERY_TIMEOUT 60)
  # A one-node Slurm cluster runs the array recipe; skips (77) without slurm-wlm and
  # munge unless HANDSYNTH_REQUIRE_SLURM=1. Serial: it starts daemons on local ports.
  add_test(NAME slurm.ArrayJobThenMergeEqualsSingleRun
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/slurm_test.sh $<TARGET_FILE:handsynth>
                   ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(slurm.ArrayJobThenMergeEqualsSingleRun PROPERTIES SKIP_RETURN_CODE 77
                       TIMEOUT 600 RUN_SERIAL TRUE)
  # Every relative link of the Markdown docs (README.md, docs/, ...) resolves; no issue numbers;
  # docs/testing.md names every test file of tests/unit and tests/e2e with its suites.
  add_test(NAME docs.RelativeLinksResolve
           COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/docs_links_test.py
                   ${CMAKE_CURRENT_SOURCE_DIR})
  if(HANDSYNTH_PYTHON_BUILT)
    # The Python front end's tests (pytest, tests/python): skip (77) without pytest, numpy or
    # torch unless HANDSYNTH_REQUIRE_PYTHON=1 (.ci/run sets it).
    add_test(NAME python.pytest
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/python/run_pytest.sh ${Python_EXECUTABLE}
                     ${CMAKE_CURRENT_SOURCE_DIR}/tests/python)
    set_tests_properties(python.pytest PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900
      ENVIRONMENT "PYTHONPATH=${HANDSYNTH_PYTHON_BUILD_DIR};HANDSYNTH_CLI=$<TARGET_FILE:handsynth>;HANDSYNTH_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}")
  endif()
  # The installed copy (cmake --install) runs with the source tree's data hidden, and the
  # .deb (cpack) installs and runs (tests/install_test.sh). Not in sanitized builds: an
  # installed binary loses the build's RPATH (TSan's would load Debian's uninstrumented
  # oneTBB), and installing is the same code either way.
  if(NOT HANDSYNTH_SANITIZE)
    add_test(NAME install.InstalledCopyRunsWithoutTheSources
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/install_test.sh ${CMAKE_CURRENT_BINARY_DIR}
                     ${CMAKE_CURRENT_SOURCE_DIR} ${HANDSYNTH_PYTHON_BUILT})
    set_tests_properties(install.InstalledCopyRunsWithoutTheSources PROPERTIES
                         SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
  endif()
endif()

if(HANDSYNTH_FUZZ)
  foreach(target pose_csv pose_npy profile camera run_record sensor)
    add_executable(fuzz_${target} tests/fuzz/fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE handsynth_core)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()

if(HANDSYNTH_WITH_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB HANDSYNTH_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
  add_executable(handsynth_bench ${HANDSYNTH_BENCH_SOURCES})
  target_link_libraries(handsynth_bench PRIVATE handsynth_core benchmark::benchmark)
endif()

# Installing: the program, its data, the Slurm recipes and the Python package; the
# installed program and module find the data relative to themselves (host/util/data_dir.h).
install(TARGETS handsynth RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY data/profiles data/sensors DESTINATION ${HANDSYNTH_DATA_INSTALL_DIR})
install(FILES data/gestures.csv data/poses.csv data/README.md
        DESTINATION ${HANDSYNTH_DATA_INSTALL_DIR})
install(FILES data/figures/oblique_camera.json data/figures/palm_camera.json
              data/figures/side_camera.json
        DESTINATION ${HANDSYNTH_DATA_INSTALL_DIR}/cameras)
install(PROGRAMS cli/slurm/handsynth-array.sbatch cli/slurm/handsynth-merge.sbatch
        DESTINATION ${HANDSYNTH_DATA_INSTALL_DIR}/slurm)
install(FILES LICENSE cmake/debian/copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})
if(HANDSYNTH_PYTHON_BUILT)
  if(HANDSYNTH_PYTHON_INSTALL_DIR)
    set(HANDSYNTH_PYTHON_DEST "${HANDSYNTH_PYTHON_INSTALL_DIR}")
  else()
    # Decided at install time from the prefix then in effect (cpack installs under a staging
    # directory ending in /usr).
    install(CODE "
      if(CMAKE_INSTALL_PREFIX MATCHES \"(^|/)usr/?$\")
        set(HANDSYNTH_PYTHON_DEST lib/python3/dist-packages)
      else()
        set(HANDSYNTH_PYTHON_DEST lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages)
      endif()")
    set(HANDSYNTH_PYTHON_DEST "\${HANDSYNTH_PYTHON_DEST}")
  endif()
  install(TARGETS _handsynth LIBRARY DESTINATION ${HANDSYNTH_PYTHON_DEST}/handsynth)
  install(FILES ${HANDSYNTH_PYTHON_FILES} DESTINATION ${HANDSYNTH_PYTHON_DEST}/handsynth)
  install(DIRECTORY python/examples DESTINATION ${HANDSYNTH_DATA_INSTALL_DIR}/python)
endif()

# `cpack -G DEB` (in the build directory): a .deb for Debian 12 that installs to /usr. Its
# library dependencies come from dpkg-shlibdeps (dpkg-dev); the module's Python ones are
# declared. It is built from a portable build only (-DHANDSYNTH_NATIVE=OFF: the x86-64
# baseline): cpack refuses a -march=native one (cmake/cpack_project_config.cmake). Licence:
# Apache-2.0 (LICENSE; the package's copyright file, cmake/debian/copyright).
set(CPACK_HANDSYNTH_NATIVE ${HANDSYNTH_NATIVE})
set(CPACK_PROJECT_CONFIG_FILE ${CMAKE_CURRENT_SOURCE_DIR}/cmake/cpack_project_config.cmake)
set(CPACK_RESOURCE_FILE_LICENSE ${CMAKE_CURRENT_SOURCE_DIR}/LICENSE)
set(CPACK_PACKAGE_NAME handsynth)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "handsynth developers <handsynth@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Synthetic hand poses: NURBS hand meshes, depth, normal and part maps (OpenCL/oneTBB)")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3 (>= 3.11), python3 (<< 3.12), python3-numpy")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "pocl-opencl-icd")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "python3-torch, python3-matplotlib, slurm-client")
include(CPack)
