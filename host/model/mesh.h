// handsynth: a non-owning view of one triangle mesh, the shape writers and the rasterizer
// take (meshoptimizer style: pointers + counts, no ownership).
#pragma once

#include <cstddef>
#include <cstdint>

namespace hs {

// V vertices (positions and unit normals, 3 floats each, mm), F triangles (3 uint32 indices
// each, counter-clockwise seen from outside), V part ids (host/model/topology.h partNames()).
struct MeshView {
  const float* positions;
  const float* normals;
  const uint8_t* part_ids;
  size_t vertex_count;
  const uint32_t* indices;
  size_t triangle_count;
};

} // namespace hs
