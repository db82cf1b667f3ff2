// End-to-end benchmarks: `generate` on a pose batch (an .npy written once to /tmp) writing PLY
// meshes and EXR maps to a temporary directory, against the write-only ceiling: the same PLY and
// EXR files written from precomputed meshes and maps. Report the ratio end-to-end / write-only.
#include "host/backend_tbb.h"
#include "host/camera.h"
#include "host/dofs.h"
#include "host/exr_io.h"
#include "host/generate.h"
#include "host/mesh_io.h"
#include "host/profile.h"
#include "host/raster.h"
#include "host/topology.h"

#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>

#include <filesystem>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

constexpr size_t kPoses = 256;

std::string scratchDir(const char* what) {
  return "/tmp/handsynth_bench_" + std::to_string(getpid()) + "_" + what;
}

const hs::HandProfile& profile() {
  static const hs::HandProfile prof = hs::loadProfile("default");
  return prof;
}

// kPoses random poses inside the limits (file units), and the same as an .npy pose file.
const std::vector<float>& poses() {
  static const std::vector<float> values = [] {
    std::mt19937 rng(11);
    std::vector<float> out(kPoses * HS_NUM_DOFS);
    for (size_t p = 0; p < kPoses; ++p)
      for (int i = 0; i < HS_NUM_DOFS; ++i) {
        const hs::DofLimit& lim = profile().limits[i];
        float lo = i >= HS_DOF_ROT_X ? -25.f : lim.lo, hi = i >= HS_DOF_ROT_X ? 25.f : lim.hi;
        if (i >= HS_DOF_T_X) lo = hi = 0;
        out[p * HS_NUM_DOFS + i] = lo + (hi - lo) * float(rng() % 10000) / 10000.f;
      }
    return out;
  }();
  return values;
}

const std::string& posesNpy() {
  static const std::string path = [] {
    std::string p = scratchDir("poses") + ".npy";
    hs::writeNpy(p, hs::NpyType::kFloat32, {kPoses, size_t(HS_NUM_DOFS)}, poses().data());
    return p;
  }();
  return path;
}

void setCounters(benchmark::State& state, size_t files, double bytes) {
  state.counters["poses/s"] =
      benchmark::Counter(double(kPoses), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["files/s"] =
      benchmark::Counter(double(files), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MB/s"] =
      benchmark::Counter(bytes / 1e6, benchmark::Counter::kIsIterationInvariantRate);
}

// args: tess, image size, back end (0 tbb, 1 opencl)
void BM_EndToEnd(benchmark::State& state) {
  hs::GenerateOptions opt;
  opt.poses_path = posesNpy();
  opt.out_dir = scratchDir("e2e");
  opt.tess = int(state.range(0));
  opt.width = opt.height = int(state.range(1));
  opt.backend = state.range(2) ? hs::BackendChoice::kOpenCl : hs::BackendChoice::kTbb;
  opt.mesh = hs::MeshFormat::kPly;
  opt.quiet = true;
  hs::GenerateReport report;
  for (auto _ : state) report = hs::runGenerate(opt, nullptr);
  std::filesystem::remove_all(opt.out_dir);
  setCounters(state, report.files, double(report.bytes));
}

// The I/O ceiling: the same PLY + EXR files from precomputed meshes and maps.
void BM_WriteOnly(benchmark::State& state) {
  const hs::Topology topo = hs::buildTopology(int(state.range(0)));
  const int size = int(state.range(1));
  std::vector<float> dofs(kPoses * HS_NUM_DOFS), ctrl(kPoses * hs::kCtrlFloatsPerPose);
  std::vector<float> joints(kPoses * hs::kJointFloatsPerPose);
  for (size_t p = 0; p < kPoses; ++p)
    hs::poseToKernelUnits(&dofs[p * HS_NUM_DOFS], &poses()[p * HS_NUM_DOFS]);
  hs::controlNetsTbb(ctrl.data(), joints.data(), profile().rig, dofs.data(), kPoses);
  std::vector<float> pos(kPoses * topo.vertex_count * 3), nrm(pos.size());
  hs::surfacesTbb(pos.data(), nrm.data(), topo, ctrl.data(), kPoses);
  const hs::Camera cam = hs::presetCamera("back", size, size);
  std::vector<hs::RasterMaps> maps(kPoses);
  tbb::parallel_for(size_t(0), kPoses, [&](size_t i) {
    hs::RasterScratch scratch;
    hs::rasterize(maps[i], scratch, cam, &pos[i * topo.vertex_count * 3],
                  &nrm[i * topo.vertex_count * 3], topo.vertex_count, topo.indices.data(),
                  topo.triangle_count, topo.part_ids.data());
  });
  const std::string dir = scratchDir("write");
  std::filesystem::create_directories(dir);
  for (auto _ : state) {
    tbb::parallel_for(size_t(0), kPoses, [&](size_t i) {
      std::string name = dir + "/" + std::to_string(i);
      hs::MeshView view{&pos[i * topo.vertex_count * 3],
                        &nrm[i * topo.vertex_count * 3],
                        topo.part_ids.data(),
                        topo.vertex_count,
                        topo.indices.data(),
                        topo.triangle_count};
      hs::writePly(name + ".ply", view);
      hs::writeMapsExr(name + ".exr", maps[i], cam, {i, "", "default", "back"},
                       hs::kDefaultExrCodec, false);
    });
  }
  double bytes = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) bytes += double(e.file_size());
  std::filesystem::remove_all(dir);
  setCounters(state, 2 * kPoses, bytes);
}

// Mesh write alone: 64 poses' PLY (or OBJ) files in parallel from precomputed meshes.
void BM_MeshWrite(benchmark::State& state) {
  const bool obj = state.range(0) == 1;
  const hs::Topology topo = hs::buildTopology(8);
  const size_t n = 64;
  std::vector<float> dofs(n * HS_NUM_DOFS), ctrl(n * hs::kCtrlFloatsPerPose);
  for (size_t p = 0; p < n; ++p)
    hs::poseToKernelUnits(&dofs[p * HS_NUM_DOFS], &poses()[p * HS_NUM_DOFS]);
  hs::controlNetsTbb(ctrl.data(), nullptr, profile().rig, dofs.data(), n);
  std::vector<float> pos(n * topo.vertex_count * 3), nrm(pos.size());
  hs::surfacesTbb(pos.data(), nrm.data(), topo, ctrl.data(), n);
  const std::string dir = scratchDir(obj ? "obj" : "ply");
  std::filesystem::create_directories(dir);
  for (auto _ : state)
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
      hs::MeshView view{&pos[i * topo.vertex_count * 3],
                        &nrm[i * topo.vertex_count * 3],
                        topo.part_ids.data(),
                        topo.vertex_count,
                        topo.indices.data(),
                        topo.triangle_count};
      std::string path = dir + "/" + std::to_string(i) + (obj ? ".obj" : ".ply");
      if (obj)
        hs::writeObj(path, view);
      else
        hs::writePly(path, view);
    });
  double bytes = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) bytes += double(e.file_size());
  std::filesystem::remove_all(dir);
  state.counters["poses/s"] =
      benchmark::Counter(double(n), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MB/s"] =
      benchmark::Counter(bytes / 1e6, benchmark::Counter::kIsIterationInvariantRate);
}

void e2eArgs(benchmark::internal::Benchmark* b) {
  for (int tess : {8, 16})
    for (int size : {128, 256}) b->Args({tess, size, 0});
  b->Args({8, 256, 1});
}

BENCHMARK(BM_EndToEnd)
    ->Name("EndToEnd")
    ->Apply(e2eArgs)
    ->ArgNames({"tess", "size", "opencl"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_MeshWrite)
    ->Name("MeshWrite/ply")
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_MeshWrite)
    ->Name("MeshWrite/obj")
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_WriteOnly)
    ->Name("WriteOnly")
    ->Args({8, 128})
    ->Args({8, 256})
    ->Args({16, 256})
    ->ArgNames({"tess", "size"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

} // namespace
