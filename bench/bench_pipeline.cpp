// End-to-end benchmarks: `generate` on a pose batch (an .npy written once to /tmp) writing PLY
// meshes and EXR maps to a temporary directory, against the write-only ceiling: the same PLY and
// EXR files written from precomputed meshes and maps. Report the ratio end-to-end / write-only.
#include "bench/bench_support.h"
#include "host/eval/evaluator_factory.h"
#include "host/eval/posed_mesh.h"
#include "host/io/exr_io.h"
#include "host/io/mesh_io.h"
#include "host/job/generate.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/random_poses.h"
#include "host/render/camera.h"
#include "host/render/raster.h"
#include "host/util/npy.h"

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <tbb/parallel_for.h>

#include <filesystem>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

constexpr size_t kPoses = 256;

std::string scratchDir(const char* what) {
  return "/tmp/handsynth_bench_" + std::to_string(getpid()) + "_" + what;
}

const hs::HandProfile& profile() {
  // HANDSYNTH_BENCH_PROFILE picks another profile (e.g. tubes, the tube palm before the palm
  // sheet).
  static const hs::HandProfile prof = hs::loadProfile(hs::benchProfileName());
  return prof;
}

// kPoses random poses inside the limits, global rotations within +-25 deg, no translation
// (file units), and the same as an .npy pose file.
const std::vector<float>& poses() {
  static const std::vector<float> values = [] {
    hs::RandomPoseRange range;
    range.max_rotation_deg = 25;
    return hs::randomPoses(profile(), 11, kPoses, range);
  }();
  return values;
}

// The first n of poses() posed on the oneTBB evaluator at tessellation `tess`.
hs::PosedBatch posedHands(int tess, size_t n) {
  std::unique_ptr<hs::Evaluator> eval =
      hs::makeTbbEvaluator(hs::buildSharedTopology(tess, profile().rig));
  hs::PosedBatch out;
  hs::evaluatePoses(out, *eval, profile().rig, poses().data(), n);
  return out;
}

const std::string& posesNpy() {
  static const std::string path = [] {
    std::string p = scratchDir("poses") + ".npy";
    hs::writeNpy(p, hs::NpyType::kFloat32, {kPoses, size_t(HS_NUM_DOFS)}, poses().data());
    // Removed when the benchmark binary exits (it was left in /tmp before).
    static const std::string removed_at_exit = p;
    std::atexit([] { std::remove(removed_at_exit.c_str()); });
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
  hs::RunSpec opt;
  opt.poses_path = posesNpy();
  opt.out_dir = scratchDir("e2e");
  opt.profile = hs::benchProfileName(); // the profile the poses were drawn for
  opt.tess = int(state.range(0));
  opt.view.width = opt.view.height = int(state.range(1));
  opt.backend = state.range(2) ? hs::Backend::kOpenCl : hs::Backend::kTbb;
  opt.outputs.mesh = hs::MeshFormat::kPly;
  opt.quiet = true;
  hs::GenerateReport report;
  for (auto _ : state) {
    // Each iteration a fresh directory (a run refuses another run's outputs;
    // --overwrite would time their removal too).
    state.PauseTiming();
    std::filesystem::remove_all(opt.out_dir);
    state.ResumeTiming();
    report = hs::runGenerate(opt, nullptr);
  }
  std::filesystem::remove_all(opt.out_dir);
  setCounters(state, report.files, double(report.bytes));
}

// The I/O ceiling: the same PLY + EXR files from precomputed meshes and maps.
void BM_WriteOnly(benchmark::State& state) {
  const hs::Topology topo = hs::buildTopology(int(state.range(0)), profile().rig);
  const int size = int(state.range(1));
  const hs::PosedBatch hands = posedHands(topo.tess, kPoses);
  const hs::Camera cam = hs::presetCamera("back", size, size);
  std::vector<hs::RasterMaps> maps(kPoses);
  tbb::parallel_for(size_t(0), kPoses, [&](size_t i) {
    hs::RasterScratch scratch;
    const hs::MeshView mesh = hands.mesh(i, topo);
    hs::rasterize(maps[i], scratch, cam, mesh.positions, mesh.normals, mesh.vertex_count,
                  mesh.indices, mesh.triangle_count, mesh.part_ids);
  });
  const std::string dir = scratchDir("write");
  std::filesystem::create_directories(dir);
  for (auto _ : state) {
    tbb::parallel_for(size_t(0), kPoses, [&](size_t i) {
      std::string name = dir + "/" + std::to_string(i);
      hs::writePly(name + ".ply", hands.mesh(i, topo));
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
  const hs::Topology topo = hs::buildTopology(8, profile().rig);
  const size_t n = 64;
  const hs::PosedBatch hands = posedHands(topo.tess, n);
  const std::string dir = scratchDir(obj ? "obj" : "ply");
  std::filesystem::create_directories(dir);
  for (auto _ : state)
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
      const hs::MeshView view = hands.mesh(i, topo);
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
