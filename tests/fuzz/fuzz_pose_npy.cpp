// libFuzzer target: the .npy pose reader (host/poses/npy_pose_source.cpp), chunk by chunk, with
// and without clamping.
#include "host/model/profile.h"
#include "host/poses/pose_source.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const hs::HandProfile profile = hs::loadProfile("default");
  const std::string path = hs_fuzz::writeInput(data, size, ".npy");
  for (bool clamp : {false, true}) {
    hs_fuzz::expectOnlyHsErrors([&] {
      hs::PoseFileOptions o;
      o.clamp = clamp;
      auto source = hs::openPoseFile(path, profile, o);
      hs::PoseBatch batch;
      for (int chunks = 0; chunks < 10000; ++chunks) {
        source->next(batch, 7);
        if (batch.count == 0) break;
      }
    });
  }
  return 0;
}
