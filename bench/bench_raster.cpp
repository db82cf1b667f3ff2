// Rasterizer benchmarks: the default hand at T = 8 (7,520 triangles) through the "back" preset,
// one view per iteration on one thread, and 16 poses x 5 presets serially and in parallel with
// oneTBB. Also the interpenetration measure per pose next to evaluating the same poses' meshes,
// per profile.
// Target: 40 M triangles/s at 256 x 256 on one thread.
#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/pose_io.h"
#include "host/poses/random_poses.h"
#include "host/render/camera.h"
#include "host/render/penetration.h"
#include "host/render/raster.h"

#include <benchmark/benchmark.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace {

struct HandBatch {
  hs::Topology topo;
  size_t count = 0;
  std::vector<float> poses;    // count x kNumDofs, file units
  std::vector<float> pos, nrm; // count x V x 3
};

// 16 poses: the rest pose first, then random finger poses inside the limits with global
// rotations in [-30, 30] deg (the range of data/poses.csv), no translation.
const HandBatch& hands() {
  static HandBatch batch = [] {
    const hs::HandProfile prof = hs::loadProfile("default");
    HandBatch b;
    b.topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
    b.count = 16;
    hs::RandomPoseRange range;
    range.max_rotation_deg = 30;
    std::vector<float> poses = hs::randomPoses(prof, 11, b.count, range);
    std::copy(prof.rest.begin(), prof.rest.end(), poses.begin()); // pose 0: the rest pose
    for (int i = HS_DOF_ROT_X; i < HS_NUM_DOFS; ++i) poses[size_t(i)] = 0;
    std::unique_ptr<hs::Evaluator> eval = hs::makeSerialEvaluator(hs::borrowTopology(b.topo));
    hs::PosedBatch posed;
    hs::evaluatePoses(posed, *eval, prof.rig, poses.data(), b.count);
    b.pos = std::move(posed.positions);
    b.nrm = std::move(posed.normals);
    b.poses = std::move(poses);
    return b;
  }();
  return batch;
}

void BM_RasterHand(benchmark::State& state) {
  const int size = int(state.range(0));
  const HandBatch& b = hands();
  const hs::Camera cam = hs::presetCamera("back", size, size);
  hs::RasterMaps maps;
  hs::RasterScratch scratch;
  for (auto _ : state) {
    hs::rasterize(maps, scratch, cam, b.pos.data(), b.nrm.data(), b.topo.vertex_count,
                  b.topo.indices.data(), b.topo.triangle_count, b.topo.part_ids.data());
    benchmark::DoNotOptimize(maps.depth.data());
    benchmark::ClobberMemory();
  }
  state.counters["triangles/s"] = benchmark::Counter(double(b.topo.triangle_count),
                                                     benchmark::Counter::kIsIterationInvariantRate);
  state.counters["views/s"] =
      benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RasterHand)->Arg(256)->Arg(128)->Unit(benchmark::kMicrosecond);

// 16 poses x 5 presets per iteration: kParallel, one task per (pose, preset) with
// tbb::parallel_for, each thread with its own maps and scratch; else the same views in a loop
// on one thread (the baseline of the parallel speed-up).
template <bool kParallel> void BM_RasterPosesPresets(benchmark::State& state) {
  const int size = int(state.range(0));
  const HandBatch& b = hands();
  std::vector<hs::Camera> cams;
  for (const std::string& name : hs::cameraPresetNames())
    cams.push_back(hs::presetCamera(name, size, size));
  struct Local {
    hs::RasterMaps maps;
    hs::RasterScratch scratch;
  };
  tbb::enumerable_thread_specific<Local> locals;
  const size_t tasks = b.count * cams.size();
  const size_t v3 = b.topo.vertex_count * 3;
  auto view = [&](size_t task) {
    Local& l = locals.local();
    const size_t pose = task / cams.size();
    hs::rasterize(l.maps, l.scratch, cams[task % cams.size()], &b.pos[pose * v3], &b.nrm[pose * v3],
                  b.topo.vertex_count, b.topo.indices.data(), b.topo.triangle_count,
                  b.topo.part_ids.data());
    benchmark::DoNotOptimize(l.maps.depth.data());
  };
  for (auto _ : state) {
    if (kParallel)
      tbb::parallel_for(size_t(0), tasks, view);
    else
      for (size_t task = 0; task < tasks; ++task) view(task);
  }
  state.counters["triangles/s"] = benchmark::Counter(double(tasks * b.topo.triangle_count),
                                                     benchmark::Counter::kIsIterationInvariantRate);
  state.counters["views/s"] =
      benchmark::Counter(double(tasks), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK_TEMPLATE(BM_RasterPosesPresets, false)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_TEMPLATE(BM_RasterPosesPresets, true)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The interpenetration measure (host/render/penetration.h) per pose next to evaluating the same
// poses' meshes, per profile (the palm sheet of `default`, the tube palm of `tubes`), at
// T = 8 on one thread: the first 64 poses of data/poses.csv (the typical poses of a run).
// Report the ratios Penetration / Surfaces (surface samples from ready control nets) and
// Penetration / Evaluate (control nets + surfaces) of their per-pose times.
struct ProfileBatch {
  hs::HandProfile prof;
  hs::Topology topo;
  hs::PosedBatch posed; // the poses' control nets and meshes
  hs::PenetrationModel model;
  std::vector<float> poses; // file units
};

const ProfileBatch& profileBatch(const std::string& name) {
  static std::map<std::string, std::unique_ptr<ProfileBatch>> made;
  std::unique_ptr<ProfileBatch>& slot = made[name];
  if (!slot) {
    slot = std::make_unique<ProfileBatch>();
    ProfileBatch& b = *slot;
    b.prof = hs::loadProfile(name);
    b.topo = hs::buildTopology(hs::kDefaultTess, b.prof.rig);
    const hs::PoseBatch file =
        hs::readPoses(std::string(HANDSYNTH_DATA_DIR) + "/poses.csv", b.prof);
    const size_t count = std::min<size_t>(64, file.count);
    b.poses.assign(file.pose(0), file.pose(0) + count * hs::kNumDofs);
    std::unique_ptr<hs::Evaluator> eval = hs::makeSerialEvaluator(hs::borrowTopology(b.topo));
    hs::evaluatePoses(b.posed, *eval, b.prof.rig, b.poses.data(), count);
    const hs::PosedBatch rest = hs::posedMesh(b.prof, b.topo, b.prof.rest.data());
    b.model = hs::makePenetrationModel(b.topo, rest.positions.data());
  }
  return *slot;
}

void BM_PenetrationPerPose(benchmark::State& state, const std::string& profile) {
  const ProfileBatch& b = profileBatch(profile);
  double deepest = 0;
  for (auto _ : state)
    for (size_t pose = 0; pose < b.posed.count; ++pose) {
      const hs::Penetration p = hs::measurePenetration(b.model, b.posed.positionsOf(pose, b.topo));
      deepest = std::max(deepest, p.depth_mm);
      benchmark::DoNotOptimize(p);
    }
  state.counters["poses/s"] =
      benchmark::Counter(double(b.posed.count), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["deepest_mm"] = deepest;
}

void BM_SurfacesPerPose(benchmark::State& state, const std::string& profile) {
  const ProfileBatch& b = profileBatch(profile);
  std::unique_ptr<hs::Evaluator> eval = hs::makeSerialEvaluator(hs::borrowTopology(b.topo));
  std::vector<float> pos(b.posed.positions.size()), nrm(pos.size());
  for (auto _ : state) {
    eval->surfaces(pos.data(), nrm.data(), b.posed.ctrl.data(), b.posed.count);
    benchmark::DoNotOptimize(pos.data());
  }
  state.counters["poses/s"] =
      benchmark::Counter(double(b.posed.count), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_EvaluatePerPose(benchmark::State& state, const std::string& profile) {
  const ProfileBatch& b = profileBatch(profile);
  std::unique_ptr<hs::Evaluator> eval = hs::makeSerialEvaluator(hs::borrowTopology(b.topo));
  hs::PosedBatch posed;
  for (auto _ : state) {
    hs::evaluatePoses(posed, *eval, b.prof.rig, b.poses.data(), b.posed.count);
    benchmark::DoNotOptimize(posed.positions.data());
  }
  state.counters["poses/s"] =
      benchmark::Counter(double(b.posed.count), benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK_CAPTURE(BM_PenetrationPerPose, default, std::string("default"))
    ->Name("PerPose/penetration/default")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_SurfacesPerPose, default, std::string("default"))
    ->Name("PerPose/surfaces/default")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_EvaluatePerPose, default, std::string("default"))
    ->Name("PerPose/evaluate/default")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PenetrationPerPose, tubes, std::string("tubes"))
    ->Name("PerPose/penetration/tubes")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_SurfacesPerPose, tubes, std::string("tubes"))
    ->Name("PerPose/surfaces/tubes")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_EvaluatePerPose, tubes, std::string("tubes"))
    ->Name("PerPose/evaluate/tubes")
    ->Unit(benchmark::kMicrosecond);

} // namespace
