// Stage benchmarks: control nets and surface evaluation, serial vs oneTBB, 1,000 poses/batch.
// Report ratios from one run (absolute times drift on shared machines).
#include "bench/bench_support.h"
#include "host/eval/cl_evaluator.h"
#include "host/eval/evaluator_factory.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/shape.h"
#include "host/model/topology.h"
#include "host/poses/pose_io.h"
#include "host/poses/random_poses.h"

#include <benchmark/benchmark.h>

#include <array>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

constexpr size_t kBatch = 1000;

const hs::HandProfile& profile() {
  // HANDSYNTH_BENCH_PROFILE picks another profile (e.g. tubes, the tube palm before the palm
  // sheet).
  static const hs::HandProfile prof = hs::loadProfile(hs::benchProfileName());
  return prof;
}

// Random poses inside the limits (translation within +-20 mm), kernel units.
const std::vector<float>& batchDofs() {
  static const std::vector<float> dofs = [] {
    hs::RandomPoseRange range;
    range.max_translation_mm = 20;
    const std::vector<float> file_units = hs::randomPoses(profile(), 7, kBatch, range);
    std::vector<float> out(kBatch * HS_NUM_DOFS);
    for (size_t p = 0; p < kBatch; ++p)
      hs::poseToKernelUnits(&out[p * HS_NUM_DOFS], &file_units[p * HS_NUM_DOFS]);
    return out;
  }();
  return dofs;
}

// One evaluator per (back end, T), made once: the OpenCL program is built (and PoCL's
// work-group functions compiled by a warm-up launch) before any timing starts.
hs::Evaluator* evaluator(hs::Backend backend, int tess) {
  static std::map<std::pair<hs::Backend, int>, std::unique_ptr<hs::Evaluator>> made;
  auto& slot = made[{backend, tess}];
  if (!slot) {
    const hs::SharedTopology topo = hs::buildSharedTopology(tess, profile().rig);
    if (backend == hs::Backend::kOpenCl) {
      if (hs::listClDevices().empty()) return nullptr;
      slot = hs::makeClEvaluator(0, topo);
    } else {
      slot = hs::makeEvaluator(backend, topo).evaluator;
    }
    // Warm-up: first launches compile and cache per-kernel code on PoCL.
    std::vector<float> ctrl(kBatch * hs::kCtrlFloatsPerPose);
    std::vector<float> pos(kBatch * topo->vertex_count * 3), nrm(pos.size());
    slot->controlNets(ctrl.data(), nullptr, profile().rig, batchDofs().data(), kBatch);
    slot->surfaces(pos.data(), nrm.data(), ctrl.data(), kBatch);
  }
  return slot.get();
}

void BM_ControlNets(benchmark::State& state, hs::Backend backend) {
  hs::Evaluator* eval = evaluator(backend, hs::kDefaultTess);
  if (!eval) return state.SkipWithError("no OpenCL device");
  std::vector<float> ctrl(kBatch * hs::kCtrlFloatsPerPose),
      joints(kBatch * hs::kJointFloatsPerPose);
  for (auto _ : state) {
    eval->controlNets(ctrl.data(), joints.data(), profile().rig, batchDofs().data(), kBatch);
    benchmark::DoNotOptimize(ctrl.data());
  }
  state.counters["poses/s"] =
      benchmark::Counter(double(kBatch), benchmark::Counter::kIsIterationInvariantRate);
}

// Shaped hands (host/model/shape.h): one rig per pose, from the population spread.
const std::vector<HsRig>& shapedRigs() {
  static const std::vector<HsRig> rigs = [] {
    std::vector<HsRig> out(kBatch);
    for (size_t i = 0; i < kBatch; ++i) {
      float shape[hs::kShapeDims];
      hs::sampleShape(shape, 7, i, 0);
      out[i] = hs::shapedRig(profile(), shape);
    }
    return out;
  }();
  return rigs;
}

// Building the rigs of a batch of shaped hands (the pipeline does it per chunk, in parallel).
void BM_ShapedRigs(benchmark::State& state) {
  std::vector<std::array<float, hs::kShapeDims>> shapes(kBatch);
  for (size_t i = 0; i < kBatch; ++i) hs::sampleShape(shapes[i].data(), 7, i, 0);
  std::vector<HsRig> rigs(kBatch);
  for (auto _ : state) {
    for (size_t i = 0; i < kBatch; ++i) rigs[i] = hs::shapedRig(profile(), shapes[i].data());
    benchmark::DoNotOptimize(rigs.data());
  }
  state.counters["poses/s"] =
      benchmark::Counter(double(kBatch), benchmark::Counter::kIsIterationInvariantRate);
}

// Control nets with a rig per pose (shaped hands) instead of one for all.
void BM_ControlNetsShaped(benchmark::State& state, hs::Backend backend) {
  hs::Evaluator* eval = evaluator(backend, hs::kDefaultTess);
  if (!eval) return state.SkipWithError("no OpenCL device");
  std::vector<float> ctrl(kBatch * hs::kCtrlFloatsPerPose),
      joints(kBatch * hs::kJointFloatsPerPose);
  const hs::RigSpan rigs(shapedRigs().data(), 1);
  for (auto _ : state) {
    eval->controlNets(ctrl.data(), joints.data(), rigs, batchDofs().data(), kBatch);
    benchmark::DoNotOptimize(ctrl.data());
  }
  state.counters["poses/s"] =
      benchmark::Counter(double(kBatch), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Surfaces(benchmark::State& state, hs::Backend backend) {
  hs::Evaluator* eval = evaluator(backend, int(state.range(0)));
  if (!eval) return state.SkipWithError("no OpenCL device");
  const hs::Topology& topo = eval->topology();
  std::vector<float> ctrl(kBatch * hs::kCtrlFloatsPerPose);
  evaluator(hs::Backend::kSerial, topo.tess)
      ->controlNets(ctrl.data(), nullptr, profile().rig, batchDofs().data(), kBatch);
  std::vector<float> pos(kBatch * topo.vertex_count * 3), nrm(pos.size());
  for (auto _ : state) {
    eval->surfaces(pos.data(), nrm.data(), ctrl.data(), kBatch);
    benchmark::DoNotOptimize(pos.data());
  }
  state.counters["poses/s"] =
      benchmark::Counter(double(kBatch), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["samples/s"] = benchmark::Counter(double(kBatch * topo.vertex_count),
                                                   benchmark::Counter::kIsIterationInvariantRate);
}

#ifdef HANDSYNTH_WITH_OPENCL
// Program build: cold (a unique comment defeats every cache) and warm (PoCL's disk cache).
void BM_ProgramBuild(benchmark::State& state) {
  if (hs::listClDevices().empty()) return state.SkipWithError("no OpenCL device");
  const bool cold = state.range(0) == 1;
  const hs::SharedTopology topo = hs::buildSharedTopology(8, profile().rig);
  static int serial = 0;
  double build = 0;
  for (auto _ : state) {
    std::string suffix = cold ? "\nint hs_cold_" + std::to_string(getpid()) + "_" +
                                    std::to_string(serial++) + "(void) { return 1; }\n"
                              : "";
    build += hs::makeClEvaluator(0, topo, suffix)->buildSeconds();
  }
  state.counters["build_s"] = build / double(state.iterations());
}

#endif

void BM_ReadPosesCsv(benchmark::State& state) {
  const size_t rows = 100000;
  std::string path = "/tmp/handsynth_bench_" + std::to_string(getpid()) + ".csv";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("id", f);
    for (const auto& d : hs::dofTable()) std::fprintf(f, ",%s", d.name);
    std::fputc('\n', f);
    for (size_t r = 0; r < rows; ++r) {
      std::fprintf(f, "p%zu", r);
      for (int i = 0; i < hs::kNumDofs; ++i) std::fprintf(f, ",%.3f", double((r * 7 + i) % 40));
      std::fputc('\n', f);
    }
    std::fclose(f);
  }
  for (auto _ : state) benchmark::DoNotOptimize(hs::readPoses(path, profile()).count);
  std::remove(path.c_str());
  state.counters["poses/s"] =
      benchmark::Counter(double(rows), benchmark::Counter::kIsIterationInvariantRate);
}

// Both stages over T and the batch size (the report of bench/report.py): one call of
// `batch` poses (the first of the 1,000), control nets then surfaces, per back end. Thread
// count: the whole binary runs with HANDSYNTH_BENCH_THREADS (bench_main.cpp; PoCL reads its
// cap once per process, so report.py runs the binary once per count).
void BM_Stage(benchmark::State& state, hs::Backend backend, bool surfaces) {
  const int tess = int(state.range(0));
  const size_t batch = size_t(state.range(1));
  hs::Evaluator* eval = evaluator(backend, tess);
  if (!eval) return state.SkipWithError("no OpenCL device");
  const hs::Topology& topo = eval->topology();
  std::vector<float> ctrl(batch * hs::kCtrlFloatsPerPose);
  std::vector<float> pos(batch * topo.vertex_count * 3), nrm(pos.size());
  eval->controlNets(ctrl.data(), nullptr, profile().rig, batchDofs().data(), batch);
  for (auto _ : state) {
    if (surfaces)
      eval->surfaces(pos.data(), nrm.data(), ctrl.data(), batch);
    else
      eval->controlNets(ctrl.data(), nullptr, profile().rig, batchDofs().data(), batch);
    benchmark::DoNotOptimize(ctrl.data());
    benchmark::DoNotOptimize(pos.data());
  }
  state.counters["poses/s"] =
      benchmark::Counter(double(batch), benchmark::Counter::kIsIterationInvariantRate);
}

void stageArgs(benchmark::internal::Benchmark* b) {
  for (int tess : {4, 8, 16}) b->Args({tess, 64});
  for (int batch : {1, 16, 256, 1000}) b->Args({8, batch});
  b->ArgNames({"tess", "batch"})->Unit(benchmark::kMicrosecond)->UseRealTime();
}

BENCHMARK_CAPTURE(BM_Stage, tbb_controlnets, hs::Backend::kTbb, false)
    ->Name("Stage/tbb/controlnets")
    ->Apply(stageArgs);
BENCHMARK_CAPTURE(BM_Stage, tbb_surfaces, hs::Backend::kTbb, true)
    ->Name("Stage/tbb/surfaces")
    ->Apply(stageArgs);
#ifdef HANDSYNTH_WITH_OPENCL
BENCHMARK_CAPTURE(BM_Stage, opencl_controlnets, hs::Backend::kOpenCl, false)
    ->Name("Stage/opencl/controlnets")
    ->Apply(stageArgs);
BENCHMARK_CAPTURE(BM_Stage, opencl_surfaces, hs::Backend::kOpenCl, true)
    ->Name("Stage/opencl/surfaces")
    ->Apply(stageArgs);
#endif

BENCHMARK_CAPTURE(BM_ControlNets, serial, hs::Backend::kSerial)
    ->Name("ControlNets/serial")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ControlNets, tbb, hs::Backend::kTbb)
    ->Name("ControlNets/tbb")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_ControlNetsShaped, tbb, hs::Backend::kTbb)
    ->Name("ControlNetsShaped/tbb")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ShapedRigs)->Name("ShapedRigs/serial")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Surfaces, serial, hs::Backend::kSerial)
    ->Name("Surfaces/serial")
    ->Arg(8)
    ->Arg(16)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Surfaces, tbb, hs::Backend::kTbb)
    ->Name("Surfaces/tbb")
    ->Arg(8)
    ->Arg(16)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
#ifdef HANDSYNTH_WITH_OPENCL
BENCHMARK_CAPTURE(BM_ControlNets, opencl, hs::Backend::kOpenCl)
    ->Name("ControlNets/opencl")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_ControlNetsShaped, opencl, hs::Backend::kOpenCl)
    ->Name("ControlNetsShaped/opencl")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Surfaces, opencl, hs::Backend::kOpenCl)
    ->Name("Surfaces/opencl")
    ->Arg(8)
    ->Arg(16)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ProgramBuild)
    ->Name("ProgramBuild/cold")
    ->Arg(1)
    ->Iterations(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ProgramBuild)
    ->Name("ProgramBuild/warm")
    ->Arg(0)
    ->Iterations(5)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
#endif
BENCHMARK(BM_ReadPosesCsv)->Unit(benchmark::kMillisecond);

} // namespace
