// handsynth: which hand a run makes. A left hand is the right hand mirrored in x (hand space),
// triangles wound the other way (docs/hand-model.md "Left hands"); kBoth picks per pose.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hs {

enum class HandSide { kRight, kLeft, kBoth };

// "right" | "left" | "both" (handSideNames()); throws hs::Error naming the value otherwise.
HandSide parseHandSide(const std::string& name);
const char* handSideName(HandSide side);
const std::vector<std::string>& handSideNames();

// Whether pose `index` is a left hand: kLeft always, kBoth when uniform01(seed, index,
// kSideStream) < 1/2 (deterministic per pose, whatever the chunking).
bool isLeftHand(HandSide hand, uint64_t seed, size_t index);

} // namespace hs
