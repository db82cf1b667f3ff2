#include "host/model/hand_side.h"

#include "host/util/error.h"
#include "host/util/names.h"
#include "host/util/random.h"

namespace hs {

namespace {

constexpr uint64_t kSideStream = 0x5349444500000000ull; // "SIDE": apart from the sampler's
constexpr HandSide kSides[] = {HandSide::kRight, HandSide::kLeft, HandSide::kBoth};

} // namespace

const std::vector<std::string>& handSideNames() {
  static const std::vector<std::string> names = {"right", "left", "both"};
  return names;
}

HandSide parseHandSide(const std::string& name) {
  if (const int i = findName(handSideNames(), name); i >= 0) return kSides[i];
  throw Error("hand: unknown value '" + name + "' (" + joinNames(handSideNames()) + ")");
}

const char* handSideName(HandSide side) {
  return handSideNames()[size_t(side)].c_str();
}

bool isLeftHand(HandSide hand, uint64_t seed, size_t index) {
  return hand == HandSide::kLeft ||
         (hand == HandSide::kBoth && uniform01(seed, index, kSideStream) < 0.5);
}

} // namespace hs
