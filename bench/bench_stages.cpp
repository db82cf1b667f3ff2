// Stage benchmarks: control nets and surface evaluation, serial vs oneTBB, 1,000 poses/batch.
// Report ratios from one run (absolute times drift on shared machines).
#include "host/backend_opencl.h"
#include "host/backend_tbb.h"
#include "host/dofs.h"
#include "host/pose_io.h"
#include "host/profile.h"
#include "host/topology.h"

#include <benchmark/benchmark.h>

#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

constexpr size_t kBatch = 1000;

const hs::HandProfile& profile() {
  static const hs::HandProfile prof = hs::loadProfile("default");
  return prof;
}

// Random poses inside the limits, kernel units.
const std::vector<float>& batchDofs() {
  static const std::vector<float> dofs = [] {
    std::mt19937 rng(7);
    std::vector<float> out(kBatch * HS_NUM_DOFS);
    for (size_t p = 0; p < kBatch; ++p) {
      float pose[HS_NUM_DOFS];
      for (int i = 0; i < HS_NUM_DOFS; ++i) {
        const hs::DofLimit& lim = profile().limits[i];
        float lo = i >= HS_DOF_T_X ? -20.f : lim.lo, hi = i >= HS_DOF_T_X ? 20.f : lim.hi;
        pose[i] = lo + (hi - lo) * float(rng() % 10000) / 10000.f;
      }
      hs::poseToKernelUnits(&out[p * HS_NUM_DOFS], pose);
    }
    return out;
  }();
  return dofs;
}

template <bool kParallel> void BM_ControlNets(benchmark::State& state) {
  std::vector<float> ctrl(kBatch * hs::kCtrlFloatsPerPose),
      joints(kBatch * hs::kJointFloatsPerPose);
  for (auto _ : state) {
    if (kParallel)
      hs::controlNetsTbb(ctrl.data(), joints.data(), profile().rig, batchDofs().data(), kBatch);
    else
      hs::controlNetsSerial(ctrl.data(), joints.data(), profile().rig, batchDofs().data(), kBatch);
    benchmark::DoNotOptimize(ctrl.data());
  }
  state.counters["poses/s"] =
      benchmark::Counter(double(kBatch), benchmark::Counter::kIsIterationInvariantRate);
}

template <bool kParallel> void BM_Surfaces(benchmark::State& state) {
  const hs::Topology topo = hs::buildTopology(int(state.range(0)));
  std::vector<float> ctrl(kBatch * hs::kCtrlFloatsPerPose);
  hs::controlNetsSerial(ctrl.data(), nullptr, profile().rig, batchDofs().data(), kBatch);
  std::vector<float> pos(kBatch * topo.vertex_count * 3), nrm(pos.size());
  for (auto _ : state) {
    if (kParallel)
      hs::surfacesTbb(pos.data(), nrm.data(), topo, ctrl.data(), kBatch);
    else
      hs::surfacesSerial(pos.data(), nrm.data(), topo, ctrl.data(), kBatch);
    benchmark::DoNotOptimize(pos.data());
  }
  state.counters["poses/s"] =
      benchmark::Counter(double(kBatch), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["samples/s"] = benchmark::Counter(double(kBatch * topo.vertex_count),
                                                   benchmark::Counter::kIsIterationInvariantRate);
}

hs::ClBackend& clBackend(int tess) {
  static std::unique_ptr<hs::ClBackend> backends[hs::kMaxTess + 1];
  if (!backends[tess]) backends[tess] = std::make_unique<hs::ClBackend>(0, hs::buildTopology(tess));
  return *backends[tess];
}

void BM_ControlNetsOpenCl(benchmark::State& state) {
  if (hs::listClDevices().empty()) return state.SkipWithError("no OpenCL device");
  hs::ClBackend& cl = clBackend(8);
  std::vector<float> ctrl(kBatch * hs::kCtrlFloatsPerPose),
      joints(kBatch * hs::kJointFloatsPerPose);
  for (auto _ : state) {
    cl.controlNets(ctrl.data(), joints.data(), profile().rig, batchDofs().data(), kBatch);
    benchmark::DoNotOptimize(ctrl.data());
  }
  state.counters["poses/s"] =
      benchmark::Counter(double(kBatch), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_SurfacesOpenCl(benchmark::State& state) {
  if (hs::listClDevices().empty()) return state.SkipWithError("no OpenCL device");
  const hs::Topology topo = hs::buildTopology(int(state.range(0)));
  hs::ClBackend& cl = clBackend(topo.tess);
  std::vector<float> ctrl(kBatch * hs::kCtrlFloatsPerPose);
  hs::controlNetsSerial(ctrl.data(), nullptr, profile().rig, batchDofs().data(), kBatch);
  std::vector<float> pos(kBatch * topo.vertex_count * 3), nrm(pos.size());
  for (auto _ : state) {
    cl.surfaces(pos.data(), nrm.data(), ctrl.data(), kBatch);
    benchmark::DoNotOptimize(pos.data());
  }
  state.counters["poses/s"] =
      benchmark::Counter(double(kBatch), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["samples/s"] = benchmark::Counter(double(kBatch * topo.vertex_count),
                                                   benchmark::Counter::kIsIterationInvariantRate);
}

// Program build: cold (a unique comment defeats every cache) and warm (PoCL's disk cache).
void BM_ProgramBuild(benchmark::State& state) {
  if (hs::listClDevices().empty()) return state.SkipWithError("no OpenCL device");
  const bool cold = state.range(0) == 1;
  const hs::Topology topo = hs::buildTopology(8);
  static int serial = 0;
  double build = 0;
  for (auto _ : state) {
    std::string suffix = cold ? "\nint hs_cold_" + std::to_string(getpid()) + "_" +
                                    std::to_string(serial++) + "(void) { return 1; }\n"
                              : "";
    hs::ClBackend cl(0, topo, suffix);
    build += cl.buildSeconds();
  }
  state.counters["build_s"] = build / double(state.iterations());
}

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

BENCHMARK(BM_ControlNets<false>)->Name("ControlNets/serial")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ControlNets<true>)
    ->Name("ControlNets/tbb")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Surfaces<false>)
    ->Name("Surfaces/serial")
    ->Arg(8)
    ->Arg(16)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Surfaces<true>)
    ->Name("Surfaces/tbb")
    ->Arg(8)
    ->Arg(16)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ControlNetsOpenCl)
    ->Name("ControlNets/opencl")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_SurfacesOpenCl)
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
BENCHMARK(BM_ReadPosesCsv)->Unit(benchmark::kMillisecond);

} // namespace
