// handsynth: the counter-based random numbers every sampler uses (poses, sides, cameras): a
// value depends only on (seed, index, stream), never on how many are drawn or in which order.
#pragma once

#include <cstdint>

namespace hs {

// Uniform in [0, 1) from (seed, index, stream): splitmix64 of the three, 53 bits.
inline uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// The key of a stage's draws for one (pose, view): `salt` tells the stages apart, so a sensor's
// noise and a background's placement from the same seed are independent.
inline uint64_t viewKey(uint64_t seed, uint64_t salt, uint64_t pose, uint64_t view) {
  return splitmix64(splitmix64(splitmix64(seed ^ salt) ^ pose) ^ view);
}

// The draws of one index under one seed, the mixing they share done once:
// CounterDraws(seed, index).uniform01(stream) == uniform01(seed, index, stream), bit for bit.
// `CounterDraws::seedMix(seed)` is the part shared by every index of a seed.
struct CounterDraws {
  static uint64_t seedMix(uint64_t seed) { return splitmix64(seed); }
  static CounterDraws fromMix(uint64_t seed_mix, uint64_t index) {
    return CounterDraws{splitmix64(seed_mix ^ index)};
  }
  CounterDraws(uint64_t seed, uint64_t index) : base(splitmix64(seedMix(seed) ^ index)) {}
  uint64_t bits(uint64_t stream) const { return splitmix64(base ^ stream); }
  double uniform01(uint64_t stream) const { return double(bits(stream) >> 11) * 0x1.0p-53; }
  uint64_t base;

private:
  explicit CounterDraws(uint64_t b) : base(b) {}
};

inline double uniform01(uint64_t seed, uint64_t index, uint64_t stream) {
  return CounterDraws(seed, index).uniform01(stream);
}

} // namespace hs
