// EXR reading helpers of the tests that check written maps (annotations, PNG depth).
#pragma once

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

#include <cstdint>
#include <string>
#include <vector>

namespace hs_test {

// The Z channel of a map file (row-major), and its size.
inline std::vector<float> readZ(const std::string& path, int& width, int& height) {
  Imf::InputFile file(path.c_str());
  Imath::Box2i dw = file.header().dataWindow();
  width = dw.max.x - dw.min.x + 1;
  height = dw.max.y - dw.min.y + 1;
  std::vector<float> z(size_t(width) * size_t(height));
  Imf::FrameBuffer fb;
  fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(z.data()), sizeof(float),
                            sizeof(float) * size_t(width)));
  file.setFrameBuffer(fb);
  file.readPixels(dw.min.y, dw.max.y);
  return z;
}

// A UINT channel (e.g. "part", "part.amodal") of a map file (row-major), and its size.
inline std::vector<uint32_t> readUintChannel(const std::string& path, const char* channel,
                                             int& width, int& height) {
  Imf::InputFile file(path.c_str());
  Imath::Box2i dw = file.header().dataWindow();
  width = dw.max.x - dw.min.x + 1;
  height = dw.max.y - dw.min.y + 1;
  std::vector<uint32_t> v(size_t(width) * size_t(height));
  Imf::FrameBuffer fb;
  fb.insert(channel, Imf::Slice(Imf::UINT, reinterpret_cast<char*>(v.data()), sizeof(uint32_t),
                                sizeof(uint32_t) * size_t(width)));
  file.setFrameBuffer(fb);
  file.readPixels(dw.min.y, dw.max.y);
  return v;
}

} // namespace hs_test
