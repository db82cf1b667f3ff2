// handsynth: mesh files (PLY, OBJ) and their readers (used by the tests and by users). The
// batched .npy output uses host/util/npy.h.
#pragma once

#include "host/model/mesh.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hs {

// Owned mesh, as read back from a file.
struct MeshData {
  std::vector<float> positions, normals;
  std::vector<uint8_t> part_ids; // empty for OBJ (OBJ has no per-vertex part id)
  std::vector<uint32_t> indices;
};

// Binary little-endian PLY: vertex x y z nx ny nz (float), part (uchar); face
// vertex_indices (list uchar int). Written atomically (hs::AtomicFile).
void writePly(const std::string& path, const MeshView& mesh);
// OBJ: v / vn lines (%.9g, round-trips floats exactly), f a//a b//b c//c (1-based).
void writeObj(const std::string& path, const MeshView& mesh);

// Readers for the files above; throw hs::Error naming the file on malformed input.
MeshData readPly(const std::string& path);
MeshData readObj(const std::string& path);

} // namespace hs
