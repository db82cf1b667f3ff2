// Background surfaces (host/render/background.h): the plane drawn exactly (each pixel's depth the
// ray-plane intersection, its normal, its part id) only where nothing of the hand is nearer; the
// hand and the camera always in front of it; the documented ranges of its placement; the same
// plane for the same (seed, pose, view).
#include "host/eval/posed_mesh.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/render/background.h"
#include "host/render/camera.h"
#include "host/render/raster.h"
#include "host/util/error.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;

struct View {
  hs::Topology topo;
  hs::PosedBatch posed;
  hs::Camera cam;
  hs::RasterMaps maps;
};

const View& handView() {
  static const View v = [] {
    View h;
    const hs::HandProfile& prof = hs_test::defaultProfile();
    h.topo = hs::buildTopology(4, prof.rig);
    h.posed = hs::posedMesh(prof, h.topo, prof.rest.data());
    h.cam.name = "above";
    h.cam.fx = h.cam.fy = 150;
    h.cam.cx = h.cam.cy = 64;
    h.cam.width = h.cam.height = 128;
    h.cam.camera_from_hand = {1, 0, 0, 0, 0, 0, 1, 80, 0, -1, 0, 450, 0, 0, 0, 1};
    hs::RasterScratch scratch;
    hs::rasterize(h.maps, scratch, h.cam, h.posed.positions.data(), h.posed.normals.data(),
                  h.topo.vertex_count, h.topo.indices.data(), h.topo.triangle_count,
                  h.topo.part_ids.data());
    return h;
  }();
  return v;
}

// How far the hand's nearest vertex is in front of `plane` (along its normal, mm).
double gapToHand(const hs::BackgroundPlane& plane) {
  const View& v = handView();
  const double* n = plane.normal;
  double nearest = 1e300;
  for (size_t k = 0; k < v.topo.vertex_count; ++k) {
    const double p[3] = {v.posed.positions[k * 3], v.posed.positions[k * 3 + 1],
                         v.posed.positions[k * 3 + 2]};
    const std::array<double, 3> c = v.cam.toCamera(p);
    nearest = std::min(nearest, n[0] * c[0] + n[1] * c[1] + n[2] * c[2] - plane.offset_mm);
  }
  return nearest;
}

hs::BackgroundPlane place(hs::BackgroundKind kind, uint64_t seed, size_t pose, size_t view) {
  const View& v = handView();
  return hs::placeBackground(kind, seed, pose, view, v.cam, v.posed.positions.data(),
                             v.topo.vertex_count);
}

TEST(Background, DrawnExactlyWhereNothingOfTheHandIsNearer) {
  const View& v = handView();
  for (hs::BackgroundKind kind :
       {hs::BackgroundKind::kPlane, hs::BackgroundKind::kWall, hs::BackgroundKind::kTable}) {
    const hs::BackgroundPlane plane = place(kind, 5, 2, 0);
    ASSERT_EQ(plane.kind, kind);
    hs::RasterMaps maps = v.maps;
    hs::drawBackground(plane, v.cam, maps);
    size_t drawn = 0;
    for (int j = 0; j < maps.height; ++j)
      for (int i = 0; i < maps.width; ++i) {
        const size_t p = size_t(j) * size_t(maps.width) + size_t(i);
        if (std::isfinite(v.maps.depth[p])) { // the hand's pixel, unchanged
          EXPECT_EQ(maps.depth[p], v.maps.depth[p]);
          EXPECT_EQ(maps.part[p], v.maps.part[p]);
          continue;
        }
        // The ray through the pixel centre, r = ((u - cx) / fx, (v - cy) / fy, 1): z = d / (n.r).
        const double rx = (i + 0.5 - v.cam.cx) / v.cam.fx, ry = (j + 0.5 - v.cam.cy) / v.cam.fy;
        const double nr = plane.normal[0] * rx + plane.normal[1] * ry + plane.normal[2];
        const double z = plane.offset_mm / nr;
        if (!(nr < 0 && z <= hs::kBackgroundFarMm)) {
          EXPECT_TRUE(std::isinf(maps.depth[p]));
          continue;
        }
        ++drawn;
        EXPECT_NEAR(maps.depth[p], z, 1e-4 * z);
        EXPECT_EQ(maps.part[p], hs::backgroundPartId());
        for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(maps.normal[p * 3 + k], float(plane.normal[k]));
      }
    EXPECT_GT(drawn, size_t(maps.width) * size_t(maps.height) / 4) << int(kind);
  }
  EXPECT_EQ(hs::backgroundPartId(), hs::partNames().size());
}

TEST(Background, TheHandAndTheCameraAreInFrontAndPlacementsStayInTheirRanges) {
  double gap_lo = 1e9, gap_hi = -1e9, tilt_hi = 0, e_lo = 90, e_hi = 0;
  for (size_t pose = 0; pose < 300; ++pose)
    for (hs::BackgroundKind kind : {hs::BackgroundKind::kWall, hs::BackgroundKind::kTable}) {
      const hs::BackgroundPlane plane = place(kind, 11, pose, 1);
      ASSERT_EQ(plane.kind, kind);
      const double* n = plane.normal;
      EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-12);
      EXPECT_LT(plane.offset_mm, 0); // the camera (the origin) in front: n . 0 > offset
      // Every vertex in front; the nearest exactly the gap away.
      const double nearest = gapToHand(plane);
      EXPECT_GE(nearest, 0);
      if (kind == hs::BackgroundKind::kWall) {
        gap_lo = std::min(gap_lo, nearest), gap_hi = std::max(gap_hi, nearest);
        tilt_hi = std::max(tilt_hi, std::acos(-n[2]) * 180 / kPi);
        EXPECT_LE(std::acos(-n[2]) * 180 / kPi, 30 + 1e-9);
        EXPECT_GE(nearest, 50 - 1e-9);
        EXPECT_LE(nearest, 400 + 1e-9);
      } else {
        EXPECT_EQ(n[0], 0);
        const double e = std::asin(-n[2]) * 180 / kPi; // the camera's elevation above it
        e_lo = std::min(e_lo, e), e_hi = std::max(e_hi, e);
        EXPECT_GE(e, 25 - 1e-9);
        EXPECT_LE(e, 65 + 1e-9);
        EXPECT_LE(nearest, 60 + 1e-9);
      }
    }
  // The draws span their ranges.
  EXPECT_LT(gap_lo, 70);
  EXPECT_GT(gap_hi, 380);
  EXPECT_GT(tilt_hi, 27);
  EXPECT_LT(e_lo, 28);
  EXPECT_GT(e_hi, 62);
  // The plane kind: fixed, facing the camera, 150 mm behind the hand.
  const hs::BackgroundPlane plane = place(hs::BackgroundKind::kPlane, 1, 0, 0);
  EXPECT_EQ(plane.normal[2], -1);
  EXPECT_EQ(place(hs::BackgroundKind::kPlane, 2, 9, 3).offset_mm, plane.offset_mm);
}

TEST(Background, CountedFromSeedPoseAndView) {
  const hs::BackgroundPlane a = place(hs::BackgroundKind::kWall, 3, 4, 1);
  const hs::BackgroundPlane b = place(hs::BackgroundKind::kWall, 3, 4, 1);
  EXPECT_EQ(a.offset_mm, b.offset_mm);
  EXPECT_EQ(a.normal[0], b.normal[0]);
  EXPECT_NE(a.offset_mm, place(hs::BackgroundKind::kWall, 4, 4, 1).offset_mm);
  EXPECT_NE(a.offset_mm, place(hs::BackgroundKind::kWall, 3, 5, 1).offset_mm);
  EXPECT_NE(a.offset_mm, place(hs::BackgroundKind::kWall, 3, 4, 2).offset_mm);
  EXPECT_EQ(place(hs::BackgroundKind::kNone, 3, 4, 1).kind, hs::BackgroundKind::kNone);
  EXPECT_EQ(hs::parseBackground("table"), hs::BackgroundKind::kTable);
  EXPECT_THROW(hs::parseBackground("floor"), hs::Error);
}

} // namespace

namespace {

hs::BackgroundPlane placeSpec(const hs::BackgroundSpec& spec, uint64_t seed, size_t pose) {
  const View& v = handView();
  return hs::placeBackground(spec, seed, pose, 0, v.cam, v.posed.positions.data(),
                             v.topo.vertex_count);
}

std::string errorOf(const std::string& text) {
  try {
    hs::parseBackgroundJson(text, "bg.json");
  } catch (const hs::Error& e) {
    return e.what();
  }
  return "";
}

TEST(Background, AFileGivesItsRuleItsOwnRanges) {
  // A file with a built-in kind's ranges places the same planes, bit for bit.
  const hs::BackgroundSpec wall = hs::parseBackgroundJson(
      R"({"name": "w", "rule": "wall", "gap_mm": [50, 400], "tilt_deg": [0, 30]})", "w.json");
  const hs::BackgroundSpec table = hs::parseBackgroundJson(
      R"({"name": "t", "rule": "table", "gap_mm": [0, 60], "elevation_deg": [25, 65]})", "t.json");
  for (size_t pose = 0; pose < 20; ++pose) {
    const hs::BackgroundPlane a = placeSpec(wall, 5, pose),
                              b = place(hs::BackgroundKind::kWall, 5, pose, 0);
    EXPECT_EQ(a.offset_mm, b.offset_mm);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(a.normal[k], b.normal[k]);
    EXPECT_EQ(placeSpec(table, 5, pose).offset_mm,
              place(hs::BackgroundKind::kTable, 5, pose, 0).offset_mm);
  }
  // Its own ranges: a far, nearly square-on wall; a table seen steeply from above. Measured on
  // the planes themselves (the gap from the hand's nearest vertex, the tilt and elevation from
  // the normal).
  const hs::BackgroundSpec far_wall = hs::parseBackgroundJson(
      R"({"name": "far", "description": "x", "rule": "wall", "gap_mm": [600, 700], "tilt_deg": [2, 4]})",
      "far.json");
  const hs::BackgroundSpec steep = hs::parseBackgroundJson(
      R"({"name": "steep", "rule": "table", "gap_mm": [10, 10], "elevation_deg": [80, 85]})",
      "steep.json");
  for (size_t pose = 0; pose < 100; ++pose)
    for (const hs::BackgroundSpec* spec : {&far_wall, &steep}) {
      const hs::BackgroundPlane plane = placeSpec(*spec, 8, pose);
      ASSERT_EQ(plane.kind, spec->kind);
      const double* n = plane.normal;
      const double nearest = gapToHand(plane);
      EXPECT_GE(nearest, spec->gap_mm[0] - 1e-6);
      EXPECT_LE(nearest, spec->gap_mm[1] + 1e-6);
      if (spec == &far_wall) {
        const double tilt = std::acos(-n[2]) * 180 / kPi;
        EXPECT_GE(tilt, 2 - 1e-9);
        EXPECT_LE(tilt, 4 + 1e-9);
      } else {
        const double e = std::asin(-n[2]) * 180 / kPi;
        EXPECT_GE(e, 80 - 1e-9);
        EXPECT_LE(e, 85 + 1e-9);
      }
    }
  // The built-in kind by name has the same ranges (the JSON differs in the name only).
  hs::BackgroundSpec named = wall;
  named.name = "wall";
  EXPECT_EQ(hs::loadBackground("wall").json(), named.json());
  EXPECT_EQ(hs::loadBackground("wall").origin, "");
}

TEST(Background, BadFilesNameTheFileAndKey) {
  const std::pair<const char*, const char*> cases[] = {
      {R"([1])", "bg.json: (top level): expected an object"},
      {R"({"rule": "wall", "gap_mm": [1, 2], "tilt_deg": [0, 1]})", "bg.json: name:"},
      {R"({"name": "x", "gap_mm": [1, 2]})", "bg.json: rule:"},
      {R"({"name": "x", "rule": "none", "gap_mm": [1, 2]})", "bg.json: rule:"},
      {R"({"name": "x", "rule": "floor", "gap_mm": [1, 2]})", "bg.json: rule:"},
      {R"({"name": "x", "rule": "plane"})", "bg.json: gap_mm: missing"},
      {R"({"name": "x", "rule": "plane", "gap_mm": [2, 1]})", "bg.json: gap_mm: expected [lo, hi]"},
      {R"({"name": "x", "rule": "plane", "gap_mm": [1, 9000]})", "bg.json: gap_mm: expected"},
      {R"({"name": "x", "rule": "plane", "gap_mm": [1, "2"]})", "bg.json: gap_mm: expected"},
      {R"({"name": "x", "rule": "wall", "gap_mm": [1, 2]})", "bg.json: tilt_deg: missing"},
      {R"({"name": "x", "rule": "wall", "gap_mm": [1, 2], "tilt_deg": [0, 90]})",
       "bg.json: tilt_deg: expected"},
      {R"({"name": "x", "rule": "plane", "gap_mm": [1, 2], "tilt_deg": [0, 1]})",
       "bg.json: tilt_deg: only for the wall rule"},
      {R"({"name": "x", "rule": "table", "gap_mm": [1, 2], "elevation_deg": [0, 10]})",
       "bg.json: elevation_deg: expected"},
      {R"({"name": "x", "rule": "table", "gap_mm": [1, 2], "elevation_deg": [10, 20], "size": 1})",
       "bg.json: size: unknown key"},
      {R"({"name": "x", "name": "y", "rule": "plane", "gap_mm": [1, 2]})", "bg.json"},
      {R"({"name": "x", "rule": "plane", "gap_mm": [1, 1e999]})", "bg.json"},
  };
  for (const auto& [text, want] : cases) {
    const std::string e = errorOf(text);
    EXPECT_EQ(e.rfind(want, 0), 0u) << text << " -> " << e;
  }
  try {
    hs::loadBackground("/nonexistent/bg.json");
    FAIL();
  } catch (const hs::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/bg.json"), std::string::npos);
  }
}

} // namespace
