// The sensor stage (host/sensor/sensor.h) per model, against what a view costs without it:
// rasterizing the default hand (T = 8) at 256 x 256 and writing its EXR maps (the default
// codec). One view per iteration, one thread; the camera 450 mm above the back of the hand (in
// every model's range). Compare within one run: Sensor/<model> over RasterAndWrite.
#include "host/eval/posed_mesh.h"
#include "host/io/exr_io.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/render/camera.h"
#include "host/render/raster.h"
#include "host/sensor/sensor.h"

#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

constexpr int kSize = 256;

struct HandView {
  hs::Topology topo;
  hs::PosedBatch posed;
  hs::Camera cam;
  hs::RasterMaps maps;
};

const HandView& view() {
  static const HandView v = [] {
    const hs::HandProfile prof = hs::loadProfile("default");
    HandView h;
    h.topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
    h.posed = hs::posedMesh(prof, h.topo, prof.rest.data());
    h.cam.name = "above";
    h.cam.fx = h.cam.fy = 300;
    h.cam.cx = h.cam.cy = kSize / 2.0;
    h.cam.width = h.cam.height = kSize;
    h.cam.camera_from_hand = {1, 0, 0, 0, 0, 0, 1, 80, 0, -1, 0, 450, 0, 0, 0, 1};
    hs::RasterScratch scratch;
    hs::rasterize(h.maps, scratch, h.cam, h.posed.positions.data(), h.posed.normals.data(),
                  h.topo.vertex_count, h.topo.indices.data(), h.topo.triangle_count,
                  h.topo.part_ids.data());
    return h;
  }();
  return v;
}

std::string benchFile() {
  static const std::string dir = [] {
    std::string d = std::filesystem::temp_directory_path().string() + "/handsynth_bench_sensor_" +
                    std::to_string(::getpid());
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir + "/view.exr";
}

void BM_RasterAndWrite(benchmark::State& state) {
  const HandView& v = view();
  hs::RasterMaps maps;
  hs::RasterScratch scratch;
  const hs::ExrPoseInfo info{0, "rest", "default", "above"};
  for (auto _ : state) {
    hs::rasterize(maps, scratch, v.cam, v.posed.positions.data(), v.posed.normals.data(),
                  v.topo.vertex_count, v.topo.indices.data(), v.topo.triangle_count,
                  v.topo.part_ids.data());
    hs::writeMapsExr(benchFile(), maps, v.cam, info, hs::kDefaultExrCodec, false);
  }
  state.counters["views/s"] =
      benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RasterAndWrite)->Name("RasterAndWrite")->Unit(benchmark::kMicrosecond);

void BM_Sensor(benchmark::State& state, const std::string& name) {
  const HandView& v = view();
  const hs::SensorModel model = hs::loadSensor(name);
  const hs::SensorScene scene{v.posed.positions.data(), v.posed.normals.data(),
                              v.topo.vertex_count,      v.topo.indices.data(),
                              v.topo.triangle_count,    v.topo.part_ids.data()};
  hs::SensorScratch scratch;
  std::vector<float> out;
  size_t pose = 0;
  for (auto _ : state) {
    hs::applySensor(model, 1, pose++, 0, v.cam, v.maps, scene, scratch, out);
    benchmark::DoNotOptimize(out.data());
  }
  size_t valid = 0;
  for (float z : out) valid += z > 0;
  state.counters["valid_px"] = double(valid);
  state.counters["views/s"] =
      benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK_CAPTURE(BM_Sensor, kinect_v1, std::string("kinect-v1"))
    ->Name("Sensor/kinect-v1")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Sensor, kinect_azure, std::string("kinect-azure"))
    ->Name("Sensor/kinect-azure")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Sensor, realsense_d435, std::string("realsense-d435"))
    ->Name("Sensor/realsense-d435")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Sensor, nguyen, std::string("nguyen"))
    ->Name("Sensor/nguyen")
    ->Unit(benchmark::kMicrosecond);

} // namespace
