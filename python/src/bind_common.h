// handsynth._handsynth: what the binding's files share: the registration functions each area
// defines (module.cpp calls them), numpy array helpers, the translation of hs::Error into
// handsynth.Error, and the docstring helper every binding's argument list goes through.
#pragma once

#include "host/sinks/output_sink.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <initializer_list>
#include <limits>
#include <string>
#include <vector>

namespace hs::python {

namespace py = pybind11;

// One area of the module each (bind_<area>.cpp).
void registerErrors(py::module_& m);      // Error, python_wording
void registerRuntime(py::module_& m);     // threads, OpenCL and fork, data directory
void registerModel(py::module_& m);       // DOFs, shape factors, keypoints, parts, profiles
void registerSampler(py::module_& m);     // sample
void registerSynthesizer(py::module_& m); // Synthesizer, camera_count
void registerIo(py::module_& m);          // read_exr, read_png16
void registerDefaults(py::module_& m);    // defaults(): the option structs' defaults

// Each bound callable's defaults by argument name, from default-constructed option structs
// (what the py::arg defaults are spelled from too); defaults() collects them.
py::dict synthesizerDefaults();
py::dict meshesDefaults();
py::dict renderDefaults();
py::dict sampleDefaults();
py::dict profileInfoDefaults();

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

constexpr uint64_t kMaxIndex = std::numeric_limits<uint64_t>::max();

template <typename T> py::array_t<T> newArray(const std::vector<py::ssize_t>& shape) {
  return py::array_t<T>(shape);
}

// The library's messages name the command line's flags (--views, --fit); Python callers pass
// keyword arguments: each `--flag` becomes the keyword that carries it (`views=`).
std::string pythonWording(const std::string& message);

// A warning in the caller's frame (an exception if warnings are errors there).
void warn(PyObject* category, const std::string& message);

// "right", "left", "both" (hs::Error naming the value otherwise) and back.
HandSide parseHand(const std::string& hand);
const char* handName(HandSide hand);

// A docstring: `summary`, then an "Args:" section naming every argument (in order) and a
// "Returns:" paragraph when `returns` is not empty. The tests check that every argument of a
// bound function appears here.
struct ArgDoc {
  std::string name;
  std::string doc;
};
std::string docstring(const std::string& summary, std::initializer_list<ArgDoc> args,
                      const std::string& returns = "");

} // namespace hs::python

namespace hs::python {

// py::arg(name) with its default taken from `defaults` (one of the *Defaults() dicts).
inline py::arg_v argFrom(const py::dict& defaults, const char* name) {
  return py::arg(name) = py::object(defaults[name]);
}

} // namespace hs::python
