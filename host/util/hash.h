// handsynth: FNV-1a 64 of a byte string: the run records' fingerprint of an input file (a
// profile, a gesture file). Not cryptographic: it tells files apart, it does not sign them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace hs {

constexpr uint64_t kFnv1a64Basis = 0xcbf29ce484222325ull;

// Continues hash h over `size` more bytes (start with kFnv1a64Basis): streamed in blocks, the
// same as over the whole.
inline uint64_t fnv1a64(const void* data, size_t size, uint64_t h = kFnv1a64Basis) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  return h;
}

inline uint64_t fnv1a64(const std::string& bytes) {
  return fnv1a64(bytes.data(), bytes.size());
}

} // namespace hs
