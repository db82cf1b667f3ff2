// EXR writing: one 256x256 depth/normal/part map per file, per codec, serial and 64 files in
// parallel under oneTBB (OpenEXR's own pool off). Render-free: the map is synthesized.
#include "host/io/exr_io.h"
#include "host/render/camera.h"
#include "host/render/raster.h"

#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>

#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>

namespace {

constexpr int kSize = 256;
constexpr int kParallelFiles = 64;
constexpr hs::ExrCodec kCodecs[] = {hs::ExrCodec::kNone, hs::ExrCodec::kRle, hs::ExrCodec::kZips,
                                    hs::ExrCodec::kZip, hs::ExrCodec::kPiz};

// Scratch directory under /tmp, removed at exit.
struct BenchDir {
  std::string path;
  BenchDir() {
    char pattern[] = "/tmp/handsynth_bench_exr_XXXXXX";
    if (mkdtemp(pattern)) path = pattern;
  }
  ~BenchDir() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove_all(path, ec);
  }
};

const std::string& benchDir() {
  static BenchDir dir;
  return dir.path;
}

// Distance from p to the segment a-b (2D), and the segment parameter.
double segmentDistance(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay;
  double t = ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy);
  t = t < 0 ? 0 : t > 1 ? 1 : t;
  return std::hypot(px - (ax + t * dx), py - (ay + t * dy));
}

// A hand-like silhouette: an elliptical palm and five capsule fingers (three parts each), depth
// of a bulging surface ~400 mm away, normals from its gradient, +inf / 0 background. About a
// third of the pixels are foreground, as in the preset views.
hs::RasterMaps handLikeMaps() {
  hs::RasterMaps maps;
  maps.width = maps.height = kSize;
  maps.depth.assign(size_t(kSize) * kSize, std::numeric_limits<float>::infinity());
  maps.normal.assign(3 * size_t(kSize) * kSize, 0.f);
  maps.part.assign(size_t(kSize) * kSize, 0u);
  const double s = kSize / 256.0;
  struct Finger {
    double ax, ay, bx, by, r;
  };
  const Finger fingers[5] = {{88, 150, 40, 100, 11},
                             {105, 110, 95, 20, 10},
                             {128, 105, 128, 10, 10},
                             {151, 110, 162, 25, 9.5},
                             {170, 120, 200, 50, 8.5}};
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const double px = (x + 0.5) / s, py = (y + 0.5) / s;
      const size_t i = size_t(y) * kSize + size_t(x);
      double bulge = -1;
      uint32_t part = 0;
      const double eu = (px - 130) / 52, ev = (py - 165) / 62;
      if (eu * eu + ev * ev < 1) bulge = 1 - (eu * eu + ev * ev), part = 1;
      for (int f = 0; f < 5 && part == 0; ++f) {
        const Finger& g = fingers[f];
        const double d = segmentDistance(px, py, g.ax, g.ay, g.bx, g.by);
        if (d < g.r) {
          const double along = std::hypot(px - g.ax, py - g.ay) /
                               std::hypot(g.bx - g.ax, g.by - g.ay); // 0 base .. 1 tip
          bulge = 1 - (d / g.r) * (d / g.r);
          part = 2 + uint32_t(f) * 3 + uint32_t(along < 0.4 ? 0 : along < 0.75 ? 1 : 2);
        }
      }
      if (part == 0) continue; // background as assigned above
      const double z = 400 + 0.05 * px - 0.08 * py - 15 * std::sqrt(bulge);
      // Normal of the height field z(x, y), towards the camera (negative z).
      const double gx = 0.05 + 0.01 * std::sin(px * 0.1), gy = -0.08 + 0.01 * std::cos(py * 0.1);
      const bool palm = part == 1;
      const double nx = gx + (palm ? eu : 0.0), ny = gy + (palm ? ev : 0.0), nz = -1;
      const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
      maps.depth[i] = float(z);
      maps.normal[3 * i + 0] = float(nx / len);
      maps.normal[3 * i + 1] = float(ny / len);
      maps.normal[3 * i + 2] = float(nz / len);
      maps.part[i] = part;
    }
  return maps;
}

const hs::RasterMaps& benchMaps() {
  static const hs::RasterMaps maps = handLikeMaps();
  return maps;
}

hs::Camera benchCamera() {
  hs::Camera cam;
  cam.name = "palm";
  cam.fx = cam.fy = 300;
  cam.cx = cam.cy = kSize / 2.0;
  cam.width = cam.height = kSize;
  cam.camera_from_hand = {1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 400, 0, 0, 0, 1};
  return cam;
}

hs::ExrPoseInfo benchInfo(size_t index) {
  hs::ExrPoseInfo info;
  info.pose_index = index;
  info.pose_id = "pose_" + std::to_string(index);
  info.profile = "default";
  info.view = "palm";
  return info;
}

double fileSize(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? double(st.st_size) : 0.0;
}

// Args: codec index, float normals (0/1).
void BM_WriteMapsExr(benchmark::State& state) {
  const hs::ExrCodec codec = kCodecs[state.range(0)];
  const bool float_normals = state.range(1) != 0;
  const std::string path = benchDir() + "/serial_" + hs::exrCodecName(codec) + ".exr";
  for (auto _ : state)
    hs::writeMapsExr(path, benchMaps(), benchCamera(), benchInfo(7), codec, float_normals);
  const double bytes = fileSize(path);
  state.SetLabel(std::string(hs::exrCodecName(codec)) + (float_normals ? " float N" : " half N"));
  state.counters["bytes"] = bytes;
  state.counters["files/s"] =
      benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MB/s"] =
      benchmark::Counter(bytes / 1e6, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_WriteMapsExr)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0}})
    ->Args({2, 1})
    ->Args({3, 1})
    ->Args({4, 1})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

// zlib levels of zip and zips (the default job is bound by the EXR encoder). Args:
// codec index (2 zips, 3 zip), level 1..9.
void BM_WriteMapsExrZipLevel(benchmark::State& state) {
  const hs::ExrCodec codec = kCodecs[state.range(0)];
  const int level = int(state.range(1));
  const std::string path = benchDir() + "/level_" + hs::exrCodecName(codec) + ".exr";
  for (auto _ : state)
    hs::writeMapsExr(path, benchMaps(), benchCamera(), benchInfo(7), codec, false, level);
  const double bytes = fileSize(path);
  state.SetLabel(std::string(hs::exrCodecName(codec)) + " level " + std::to_string(level));
  state.counters["bytes"] = bytes;
  state.counters["files/s"] =
      benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_WriteMapsExrZipLevel)
    ->ArgsProduct({{2, 3}, {1, 2, 3, 4, 5, 6, 9}})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

// 64 distinct files per iteration, written by oneTBB workers (the generator's pattern).
void BM_WriteMapsExrParallel64(benchmark::State& state) {
  const hs::ExrCodec codec = kCodecs[state.range(0)];
  const std::string prefix = benchDir() + "/par_" + hs::exrCodecName(codec) + "_";
  for (auto _ : state)
    tbb::parallel_for(0, kParallelFiles, [&](int i) {
      hs::writeMapsExr(prefix + std::to_string(i) + ".exr", benchMaps(), benchCamera(),
                       benchInfo(size_t(i)), codec, false);
    });
  double bytes = 0;
  for (int i = 0; i < kParallelFiles; ++i) bytes += fileSize(prefix + std::to_string(i) + ".exr");
  state.SetLabel(hs::exrCodecName(codec));
  state.counters["bytes"] = bytes / kParallelFiles;
  state.counters["files/s"] =
      benchmark::Counter(double(kParallelFiles), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MB/s"] =
      benchmark::Counter(bytes / 1e6, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_WriteMapsExrParallel64)
    ->DenseRange(0, 4)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

} // namespace
