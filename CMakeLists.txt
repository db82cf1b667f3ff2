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

# -fno-math-errno: sqrt without an errno branch, so the evaluation loops vectorize.
# Determinism: no FMA contraction, so the same expression gives the same bits in every
# inlined copy (shared patch boundaries must evaluate bit-identically).
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-math-errno)
if(HANDSYNTH_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(TBB REQUIRED)
find_package(glm REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(OpenCL REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
message(STATUS "handsynth: TBB ${TBB_VERSION}, OpenEXR ${OpenEXR_VERSION}, OpenCL ${OpenCL_VERSION_STRING}")

# Kernel sources travel inside the binary: kernels/*.{h,cl} -> a generated header of raw string
# literals, regenerated whenever a kernel file changes.
set(HANDSYNTH_KERNEL_FILES kernels/hand_model.h kernels/hand_model.cl)
set(HANDSYNTH_KERNEL_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/kernel_sources.h)
add_custom_command(
  OUTPUT ${HANDSYNTH_KERNEL_HEADER}
  COMMAND ${CMAKE_COMMAND} -DOUT=${HANDSYNTH_KERNEL_HEADER}
          -DKERNEL_DIR=${CMAKE_CURRENT_SOURCE_DIR}/kernels
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${HANDSYNTH_KERNEL_FILES} cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernel sources")

add_library(handsynth_core STATIC
  ${HANDSYNTH_KERNEL_HEADER}
  host/backend_opencl.cpp
  host/dofs.cpp
  host/profile.cpp
  host/pose_io.cpp
  host/topology.cpp
  host/backend_tbb.cpp
  host/mesh_io.cpp
  host/file_util.cpp
  host/generate.cpp
  host/pose_stream.cpp
  host/camera.cpp
  host/raster.cpp
  host/exr_io.cpp
  host/preview.cpp
)
target_include_directories(handsynth_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(handsynth_core PUBLIC CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(handsynth_core PUBLIC TBB::tbb nlohmann_json::nlohmann_json glm::glm
  OpenEXR::OpenEXR OpenCL::OpenCL PNG::PNG)
target_compile_definitions(handsynth_core PUBLIC
  HANDSYNTH_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

add_executable(handsynth cli/main.cpp)
target_link_libraries(handsynth PRIVATE handsynth_core CLI11::CLI11)

if(HANDSYNTH_WITH_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  file(GLOB HANDSYNTH_TEST_SOURCES CONFIGURE_DEPENDS tests/*.cpp)
  add_executable(handsynth_tests ${HANDSYNTH_TEST_SOURCES})
  target_link_libraries(handsynth_tests PRIVATE handsynth_core GTest::gtest GTest::gtest_main)
  target_compile_definitions(handsynth_tests PRIVATE
    HANDSYNTH_CLI="$<TARGET_FILE:handsynth>"
    HANDSYNTH_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(handsynth_tests handsynth)
  include(GoogleTest)
  gtest_discover_tests(handsynth_tests DISCOVERY_TIMEOUT 60)
endif()

if(HANDSYNTH_WITH_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB HANDSYNTH_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
  add_executable(handsynth_bench ${HANDSYNTH_BENCH_SOURCES})
  target_link_libraries(handsynth_bench PRIVATE handsynth_core benchmark::benchmark)
endif()
