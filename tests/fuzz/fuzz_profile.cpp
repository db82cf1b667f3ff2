// libFuzzer target: the profile JSON reader (host/model/profile.cpp), and a shaped rig of what
// it accepts (host/model/shape.h).
#include "host/model/profile.h"
#include "host/model/shape.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  hs_fuzz::expectOnlyHsErrors([&] {
    const hs::HandProfile p = hs::parseProfile(text, "fuzz.json");
    std::array<float, hs::kShapeDims> shape = hs::meanShape();
    shape[hs::kShapeScale] = 1.1f;
    (void)hs::shapedRig(p, shape.data());
  });
  return 0;
}
