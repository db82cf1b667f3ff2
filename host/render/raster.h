// handsynth: software z-buffer rasterizer of the tessellated mesh -> depth, normal, part maps.
#pragma once

#include "host/render/camera.h"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace hs {

// Per-pixel maps of one view, row-major, row 0 at the top.
struct RasterMaps {
  int width = 0, height = 0;
  std::vector<float> depth;   // Z in mm along the optical axis; +infinity for background
  std::vector<float> normal;  // 3 floats per pixel: unit normal in camera space; 0,0,0 background
  std::vector<uint32_t> part; // part id (host/topology.h partNames()); 0 background

  void resize(int w, int h); // allocates (keeps capacity) and clears to background
  void clear();
};

// Per-vertex record of the rasterizer's set-up (an implementation detail, in the header only so
// that RasterScratch can own it): fixed-point pixel coordinates, 8 subpixel bits; x == INT32_MIN
// marks a vertex that needs clipping (z < kNearMm, far off-screen, or not finite).
struct RasterVertex {
  int32_t x = 0, y = 0;
};

// Reusable per-thread scratch (camera-space vertices etc.), so rasterizing allocates nothing per
// triangle and nothing per pose once warmed up.
struct RasterScratch {
  std::vector<float> cam; // camera-space positions, 3 per vertex (filled only when clipping)
  std::vector<float> cam_normal;
  std::vector<RasterVertex> screen; // one per vertex
  std::vector<float> attr;          // 1/z, normal/z: 4 per vertex
  std::vector<uint32_t> keep;       // triangles that survive culling
};

// Rasterize one mesh (positions and normals in hand space, mm; `indices` 3 per triangle,
// counter-clockwise seen from outside; `part_ids` per vertex) into `maps` (resized to the
// camera's image size and cleared first). Rules: edge functions with a top-left fill rule (a
// pixel centre on a shared edge belongs to exactly one triangle), near-plane clipping at
// z = kNearMm, depth test on the interpolated camera-space z, perspective-correct interpolation
// of the vertex normals (renormalized), back faces are culled only if `cull_back` (the hand is
// closed, so culling does not change the result). Part id of a pixel = part of the triangle's
// first vertex.
constexpr float kNearMm = 1.0f;
void rasterize(RasterMaps& maps, RasterScratch& scratch, const Camera& camera,
               const float* positions, const float* normals, size_t vertex_count,
               const uint32_t* indices, size_t triangle_count, const uint8_t* part_ids,
               bool cull_back = true);

} // namespace hs
