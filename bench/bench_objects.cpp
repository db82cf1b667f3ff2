// The object stage (host/render/scene_object.h) per kind, against what a view costs without
// it: placing one object against the hand (the hand evaluated again at T = 16, then the
// placement's walk) and rasterizing the view with the object and the hand alone again (the
// amodal part map), and a grasp (the fingers closed onto the object), against rasterizing the
// default hand (T = 8) at 256 x 256 alone. One pose
// per iteration, one thread, a palm-side camera. Compare within one run: Object/<stage>/<kind>
// over Object/RasterHand.
#include "host/eval/posed_mesh.h"
#include "host/job/grasp.h"
#include "host/job/pipeline.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/render/camera.h"
#include "host/render/raster.h"
#include "host/render/scene_object.h"

#include <benchmark/benchmark.h>

#include <vector>

namespace {

constexpr int kSize = 256;

struct Scene {
  hs::HandProfile prof;
  hs::Topology topo, topo16;
  hs::PosedBatch posed;
  hs::Camera cam;
};

const Scene& scene() {
  static const Scene s = [] {
    Scene h;
    h.prof = hs::loadProfile("default");
    h.topo = hs::buildTopology(hs::kDefaultTess, h.prof.rig);
    h.topo16 = hs::buildTopology(hs::kPenetrationTess, h.prof.rig);
    h.posed = hs::posedMesh(h.prof, h.topo, h.prof.rest.data());
    h.cam.name = "palm";
    h.cam.fx = h.cam.fy = 300;
    h.cam.cx = h.cam.cy = kSize / 2.0;
    h.cam.width = h.cam.height = kSize;
    // 450 mm below the palm, looking up at it (+y).
    h.cam.camera_from_hand = {-1, 0, 0, 0, 0, 0, 1, 80, 0, 1, 0, 450, 0, 0, 0, 1};
    return h;
  }();
  return s;
}

void rasterHand(hs::RasterMaps& maps, hs::RasterScratch& scratch, const Scene& s) {
  hs::rasterize(maps, scratch, s.cam, s.posed.positions.data(), s.posed.normals.data(),
                s.topo.vertex_count, s.topo.indices.data(), s.topo.triangle_count,
                s.topo.part_ids.data());
}

void BM_ObjectRasterHand(benchmark::State& state) {
  const Scene& s = scene();
  hs::RasterMaps maps;
  hs::RasterScratch scratch;
  for (auto _ : state) {
    rasterHand(maps, scratch, s);
    benchmark::DoNotOptimize(maps.depth.data());
  }
}
BENCHMARK(BM_ObjectRasterHand)->Name("Object/RasterHand")->Unit(benchmark::kMicrosecond);

void BM_ObjectPlace(benchmark::State& state) {
  const Scene& s = scene();
  const hs::ObjectKind kind = hs::ObjectKind(state.range(0));
  size_t pose = 0;
  for (auto _ : state) {
    const hs::PosedBatch hand16 = hs::posedMesh(s.prof, s.topo16, s.prof.rest.data());
    const hs::SceneObject o = hs::placeObject(kind, 1, pose++, hand16.positions.data(),
                                              s.topo16.vertex_count, hand16.jointsOf(0));
    benchmark::DoNotOptimize(o.centre[0]);
  }
  state.SetLabel(hs::objectKindNames()[size_t(kind)]);
}

// Rasterizing the view with the object (the scene's buffers built as the pipeline does), then
// the hand alone again for the amodal part map.
void BM_ObjectRasterScene(benchmark::State& state) {
  const Scene& s = scene();
  const hs::ObjectKind kind = hs::ObjectKind(state.range(0));
  const hs::PosedBatch hand16 = hs::posedMesh(s.prof, s.topo16, s.prof.rest.data());
  const hs::SceneObject o = hs::placeObject(kind, 1, 0, hand16.positions.data(),
                                            s.topo16.vertex_count, hand16.jointsOf(0));
  hs::RasterMaps maps, amodal;
  hs::RasterScratch scratch;
  hs::ObjectMesh mesh;
  std::vector<float> positions, normals;
  std::vector<uint32_t> indices;
  std::vector<uint8_t> parts;
  for (auto _ : state) {
    hs::objectMesh(o, mesh);
    const size_t n = s.topo.vertex_count;
    positions.assign(s.posed.positions.begin(), s.posed.positions.end());
    positions.insert(positions.end(), mesh.positions.begin(), mesh.positions.end());
    normals.assign(s.posed.normals.begin(), s.posed.normals.end());
    normals.insert(normals.end(), mesh.normals.begin(), mesh.normals.end());
    indices.assign(s.topo.indices.begin(), s.topo.indices.end());
    for (uint32_t i : mesh.indices) indices.push_back(uint32_t(n) + i);
    parts.assign(s.topo.part_ids.begin(), s.topo.part_ids.end());
    parts.resize(positions.size() / 3, uint8_t(hs::objectPartId()));
    hs::rasterize(maps, scratch, s.cam, positions.data(), normals.data(), positions.size() / 3,
                  indices.data(), indices.size() / 3, parts.data());
    rasterHand(amodal, scratch, s);
    benchmark::DoNotOptimize(maps.depth.data());
  }
  state.SetLabel(hs::objectKindNames()[size_t(kind)]);
}

// A grasp (host/job/grasp.h): the hand opened, the object placed, the fingers closed onto it.
void BM_ObjectGrasp(benchmark::State& state) {
  const Scene& s = scene();
  static const std::shared_ptr<const hs::HandPenetrationModel> pen =
      hs::handPenetrationModel(s.prof);
  static const hs::GraspModel model = hs::makeGraspModel(s.prof, pen->topo);
  const hs::ObjectKind kind = hs::ObjectKind(state.range(0));
  size_t pose = 0;
  for (auto _ : state) {
    std::vector<float> p(s.prof.rest.begin(), s.prof.rest.end());
    const hs::SceneObject o = hs::graspObject(kind, 1, pose++, s.prof, s.prof.rig, model, p.data());
    benchmark::DoNotOptimize(o.gap_mm[0]);
  }
  state.SetLabel(hs::objectKindNames()[size_t(kind)]);
}

void kinds(benchmark::internal::Benchmark* b) {
  for (hs::ObjectKind k : {hs::ObjectKind::kSphere, hs::ObjectKind::kCylinder, hs::ObjectKind::kBox,
                           hs::ObjectKind::kCapsule})
    b->Arg(int(k));
  b->Unit(benchmark::kMicrosecond);
}
BENCHMARK(BM_ObjectPlace)->Name("Object/Place")->Apply(kinds);
BENCHMARK(BM_ObjectRasterScene)->Name("Object/RasterScene")->Apply(kinds);
BENCHMARK(BM_ObjectGrasp)->Name("Object/Grasp")->Apply(kinds);

} // namespace
