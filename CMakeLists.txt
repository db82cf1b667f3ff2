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
# Issue 12: sanitizers for the whole build (e.g. "address,undefined" or "thread"), and the
# libFuzzer targets of the input readers (clang; tests/fuzz, run by .ci/fuzz).
set(HANDSYNTH_SANITIZE "" CACHE STRING "Build everything with -fsanitize=<list> (empty: none)")
option(HANDSYNTH_FUZZ "Build the libFuzzer targets (clang; implies address,undefined)" OFF)

# -fno-math-errno: sqrt without an errno branch, so the evaluation loops vectorize.
# Determinism: no FMA contraction, so the same expression gives the same bits in every
# inlined copy (shared patch boundaries must evaluate bit-identically).
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-math-errno)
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
find_package(glm REQUIRED)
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

# The one list of kernel sources: kernels/hand_model.h is the math (compiled by C++ too), the
# .cl file the OpenCL entry points. With OpenCL they travel inside the binary: a generated
# header of raw string literals, regenerated whenever a kernel file changes.
set(HANDSYNTH_KERNEL_FILES kernels/hand_model.h kernels/hand_model.cl)

# host/ in stage folders; includes run one way (tests/test_layers.cpp checks it):
# util <- model <- poses, eval, render <- io <- sinks <- job <- cli, bench, tests.
set(HANDSYNTH_HOST_SOURCES
  host/util/file_util.cpp
  host/util/json_text.cpp
  host/util/json_read.cpp
  host/util/npy.cpp
  host/model/dofs.cpp
  host/model/profile.cpp
  host/model/topology.cpp
  host/model/palm.cpp
  host/model/shape.cpp
  host/poses/file_pose_source.cpp
  host/poses/csv_pose_source.cpp
  host/poses/npy_pose_source.cpp
  host/poses/random_poses.cpp
  host/poses/sampler.cpp
  host/eval/evaluator_factory.cpp
  host/eval/cpu_evaluators.cpp
  host/eval/posed_mesh.cpp
  host/render/camera.cpp
  host/render/keypoints.cpp
  host/render/penetration.cpp
  host/render/raster.cpp
  host/render/section.cpp
  host/render/preview.cpp
  host/render/sampled_cameras.cpp
  host/io/mesh_io.cpp
  host/io/exr_io.cpp
  host/io/png.cpp
  host/io/controlnet_json.cpp
  host/sinks/sinks.cpp
  host/sinks/mesh_file_sinks.cpp
  host/sinks/npy_batch_sink.cpp
  host/sinks/controlnet_sink.cpp
  host/sinks/exr_sinks.cpp
  host/sinks/preview_sink.cpp
  host/sinks/png16_sink.cpp
  host/sinks/manifest_sink.cpp
  host/job/process.cpp
  host/job/progress.cpp
  host/job/pipeline.cpp
  host/job/generate.cpp
  host/job/sample.cpp
  host/job/interrupt.cpp
  host/job/run_dir.cpp
  host/job/merge.cpp
)
add_library(handsynth_core STATIC ${HANDSYNTH_HOST_SOURCES} ${HANDSYNTH_KERNEL_FILES})
target_include_directories(handsynth_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(handsynth_core PUBLIC TBB::tbb nlohmann_json::nlohmann_json glm::glm
  OpenEXR::OpenEXR PNG::PNG)
target_compile_definitions(handsynth_core PUBLIC
  HANDSYNTH_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data" HANDSYNTH_VERSION="${PROJECT_VERSION}")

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

if(HANDSYNTH_WITH_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  file(GLOB HANDSYNTH_TEST_SOURCES CONFIGURE_DEPENDS tests/*.cpp)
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
  # A one-node Slurm cluster runs the array recipe (issue 11); skips (77) without slurm-wlm and
  # munge unless HANDSYNTH_REQUIRE_SLURM=1. Serial: it starts daemons on local ports.
  add_test(NAME slurm.ArrayJobThenMergeEqualsSingleRun
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/slurm_test.sh $<TARGET_FILE:handsynth>
                   ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(slurm.ArrayJobThenMergeEqualsSingleRun PROPERTIES SKIP_RETURN_CODE 77
                       TIMEOUT 600 RUN_SERIAL TRUE)
endif()

if(HANDSYNTH_FUZZ)
  foreach(target pose_csv pose_npy profile camera run_record)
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
