// handsynth: the .npy array format (NumPy format 1.0/2.0, little-endian, C order): header text,
// whole-array write and read, header parsing for streamed readers. Knows nothing of meshes or
// poses; both the pose reader and the batched mesh output use it.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace hs {

// NPY (format 1.0, little-endian, C order).
enum class NpyType { kFloat32, kFloat64, kInt32 };
struct NpyArray {
  NpyType type = NpyType::kFloat32;
  std::vector<size_t> shape;
  std::vector<unsigned char> data; // raw little-endian bytes, product(shape) * item size
};
size_t npyItemSize(NpyType type);
// Serialize header + data to bytes (so callers can stream large arrays).
// The header is padded with spaces to a multiple of 64 bytes and to at least min_total bytes
// (so a header can be rewritten in place once the final count is known).
std::string npyHeader(NpyType type, const std::vector<size_t>& shape, size_t min_total = 0);
void writeNpy(const std::string& path, NpyType type, const std::vector<size_t>& shape,
              const void* data);
// Throws hs::Error naming the file: bad magic, unsupported version/dtype/order, truncated.
NpyArray readNpy(const std::string& path);

// What an .npy header says: the element type, the shape, where the data starts and how many
// bytes of it there are (product(shape) * item size).
struct NpyHeader {
  NpyType type = NpyType::kFloat32;
  std::vector<size_t> shape;
  size_t data_offset = 0;
  size_t data_size = 0;
};
// Parses the magic, version (1.0 or 2.0) and header dict of an .npy file from its first `size`
// bytes (at least the whole header; data bytes may follow). Accepts '<f4', '<f8' and, when
// accept_int32, '<i4', C order only. Throws hs::Error naming `path` (bad magic, unsupported
// version/dtype/order, malformed or truncated header, shape too large). Used by readNpy and by
// the .npy pose source (host/poses).
NpyHeader parseNpyHeader(const std::string& path, const char* bytes, size_t size,
                         bool accept_int32 = true);
// A shape as Python prints it: (2, 3), (5,), ().
std::string npyShapeText(const std::vector<size_t>& shape);

} // namespace hs
