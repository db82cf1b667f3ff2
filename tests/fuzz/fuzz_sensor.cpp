// libFuzzer target: the sensor and background JSON readers (host/sensor/sensor.cpp,
// host/render/background.cpp), and what they accept applied to a small rendered view (a tilted
// plane in front of a farther one: every stage has an edge, a slope and background to work on).
#include "host/render/background.h"
#include "host/render/raster.h"
#include "host/sensor/sensor.h"
#include "tests/fuzz/fuzz_support.h"

#include <vector>

namespace {

struct View {
  hs::Camera cam;
  hs::RasterMaps maps;
  std::vector<float> pos, nrm;
  std::vector<uint32_t> idx;
  std::vector<uint8_t> part;
  View() {
    cam.name = "fuzz";
    cam.fx = cam.fy = 20;
    cam.cx = 12, cam.cy = 8;
    cam.width = 24, cam.height = 16;
    cam.camera_from_hand = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    // Two quads facing the camera: a far one and a nearer, tilted one over its right half.
    const float quads[2][4][3] = {
        {{-900, -900, 900}, {-900, 900, 900}, {900, 900, 900}, {900, -900, 900}},
        {{0, -300, 400}, {0, 300, 400}, {300, 300, 520}, {300, -300, 520}}};
    for (const auto& q : quads) {
      const uint32_t base = uint32_t(part.size());
      for (const auto& p : q) {
        pos.insert(pos.end(), {p[0], p[1], p[2]});
        nrm.insert(nrm.end(), {0, 0, -1});
        part.push_back(1);
      }
      idx.insert(idx.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    }
    hs::RasterScratch rs;
    hs::rasterize(maps, rs, cam, pos.data(), nrm.data(), part.size(), idx.data(), idx.size() / 3,
                  part.data(), false);
  }
};

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const View view;
  const std::string text(reinterpret_cast<const char*>(data), size);
  hs_fuzz::expectOnlyHsErrors([&] {
    const hs::SensorModel m = hs::parseSensorJson(text, "fuzz.json");
    hs::SensorScratch scratch;
    std::vector<float> out;
    const hs::SensorScene scene{view.pos.data(), view.nrm.data(),     view.part.size(),
                                view.idx.data(), view.idx.size() / 3, view.part.data()};
    hs::applySensor(m, 1, 2, 3, view.cam, view.maps, scene, scratch, out);
    (void)hs::parseSensorJson(m.json(), "json()");
  });
  // The same text as a background file (the same strict JSON reading, other keys), and what it
  // accepts placed and drawn into the view.
  hs_fuzz::expectOnlyHsErrors([&] {
    const hs::BackgroundSpec b = hs::parseBackgroundJson(text, "fuzz.json");
    const hs::BackgroundPlane plane =
        hs::placeBackground(b, 1, 2, 3, view.cam, view.pos.data(), view.part.size());
    hs::RasterMaps maps = view.maps;
    hs::drawBackground(plane, view.cam, maps);
    (void)hs::parseBackgroundJson(b.json(), "json()");
  });
  return 0;
}
