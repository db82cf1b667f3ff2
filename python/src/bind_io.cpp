// handsynth._handsynth: readers of the image files `generate` writes (EXR maps, 16-bit PNG
// depth); handsynth.readers builds on them.
#include "python/src/bind_common.h"

#include "host/io/exr_io.h"
#include "host/io/png.h"

#include <cstring>
#include <string>
#include <vector>

namespace hs::python {

namespace {

py::dict readExrFile(const std::string& path) {
  ExrImage image;
  {
    py::gil_scoped_release release;
    image = readExr(path);
  }
  const auto H = py::ssize_t(image.height), W = py::ssize_t(image.width);
  py::dict channels;
  for (const ExrChannel& c : image.channels) {
    switch (c.type) {
    case ExrChannel::Type::kUint: {
      auto a = newArray<uint32_t>({H, W});
      std::memcpy(a.mutable_data(), c.uints.data(), c.uints.size() * 4);
      channels[py::str(c.name)] = a;
      break;
    }
    case ExrChannel::Type::kHalf: {
      py::array a(py::dtype("float16"), std::vector<py::ssize_t>{H, W});
      std::memcpy(a.mutable_data(), c.halves.data(), c.halves.size() * 2);
      channels[py::str(c.name)] = a;
      break;
    }
    case ExrChannel::Type::kFloat: {
      auto a = newArray<float>({H, W});
      std::memcpy(a.mutable_data(), c.floats.data(), c.floats.size() * 4);
      channels[py::str(c.name)] = a;
      break;
    }
    }
  }
  py::dict attributes;
  for (const ExrAttribute& a : image.attributes) {
    switch (a.kind) {
    case ExrAttribute::Kind::kDouble:
    case ExrAttribute::Kind::kFloat:
      attributes[py::str(a.name)] = a.numbers[0];
      break;
    case ExrAttribute::Kind::kInt:
      attributes[py::str(a.name)] = (long long)a.numbers[0];
      break;
    case ExrAttribute::Kind::kString:
      attributes[py::str(a.name)] = a.text;
      break;
    case ExrAttribute::Kind::kMatrix: {
      auto m = newArray<double>({4, 4});
      std::memcpy(m.mutable_data(), a.numbers.data(), 16 * sizeof(double));
      attributes[py::str(a.name)] = m;
      break;
    }
    case ExrAttribute::Kind::kOther:
      break; // the file's structure (channels, compression, windows): not data
    }
  }
  py::dict d;
  d["width"] = image.width;
  d["height"] = image.height;
  d["channels"] = channels;
  d["attributes"] = attributes;
  return d;
}

py::array_t<uint16_t> readPng16File(const std::string& path) {
  Gray16Image image;
  {
    py::gil_scoped_release release;
    image = readPng16(path);
  }
  auto a = newArray<uint16_t>({py::ssize_t(image.height), py::ssize_t(image.width)});
  std::memcpy(a.mutable_data(), image.pixels.data(), image.pixels.size() * 2);
  return a;
}

} // namespace

void registerIo(py::module_& m) {
  m.def("read_exr", &readExrFile, py::arg("path"),
        docstring("Every channel and attribute of an EXR file.", {{"path", "the file (str)"}},
                  "a dict: width, height, channels ({name: (H, W) array: uint32, float16 or "
                  "float32 as stored}), attributes ({name: number, str or (4, 4) float64 "
                  "matrix}; the file's structure attributes left out)")
            .c_str());
  m.def(
      "read_png16", &readPng16File, py::arg("path"),
      docstring("A 16-bit grey PNG's pixels.", {{"path", "the file (str)"}}, "(H, W) uint16 array")
          .c_str());
}

} // namespace hs::python
