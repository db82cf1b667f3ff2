// handsynth: FNV-1a 64 of a byte string: the run records' fingerprint of an input file (a
// profile, a gesture file). Not cryptographic: it tells files apart, it does not sign them.
#pragma once

#include <cstdint>
#include <string>

namespace hs {

inline uint64_t fnv1a64(const std::string& bytes) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

} // namespace hs
