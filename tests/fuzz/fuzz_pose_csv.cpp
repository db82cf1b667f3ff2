// libFuzzer target: the CSV pose reader (host/poses/csv_pose_source.cpp), chunk by chunk, with
// and without clamping.
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hs_fuzz::readPoseFile(data, size, ".csv");
  return 0;
}
