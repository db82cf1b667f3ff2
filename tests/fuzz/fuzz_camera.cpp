// libFuzzer target: the camera JSON reader (host/render/camera.cpp loadCameras).
#include "host/render/camera.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = hs_fuzz::writeInput(data, size, ".json");
  hs_fuzz::expectOnlyHsErrors([&] { (void)hs::loadCameras(path, 64, 48); });
  return 0;
}
