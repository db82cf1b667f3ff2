// handsynth._handsynth: the process's state: oneTBB's thread count, OpenCL after fork, and
// where the bundled data is found.
#include "python/src/bind_common.h"

#include "host/eval/cl_fork.h"
#include "host/eval/evaluator_factory.h"
#include "host/util/data_dir.h"
#include "host/util/error.h"

#include <pybind11/stl.h>

#include <tbb/global_control.h>

#include <memory>
#include <string>
#include <utility>

namespace hs::python {

namespace {

std::unique_ptr<tbb::global_control> g_threads;

void setNumThreads(int n) {
  if (n < 0 || n > 1024) throw Error("threads: " + std::to_string(n) + " outside 0..1024");
  g_threads.reset();
  if (n > 0)
    g_threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                      size_t(n));
}

} // namespace

void registerRuntime(py::module_& m) {
  m.attr("OPENCL_BUILT_IN") = openClBuiltIn();
  m.def("opencl_inherited_through_fork", &openClInheritedThroughFork,
        docstring("Whether this process was forked after its parent used OpenCL (PoCL's "
                  "runtime does not survive fork: backend \"auto\" then runs on oneTBB and "
                  "\"opencl\" raises handsynth.Error).",
                  {}, "bool")
            .c_str());
  m.def("set_num_threads", &setNumThreads, py::arg("n"),
        docstring("Caps the oneTBB threads every later call of this process uses.",
                  {{"n", "1..1024 threads, or 0 for oneTBB's default (all cores)"}})
            .c_str());
  m.def(
      "data_dir", [] { return std::make_pair(dataDir(), std::string(dataDirOrigin())); },
      docstring("Where the bundled data (profiles, gestures, cameras) is read from.", {},
                "(directory, origin): origin is \"environment\" ($HANDSYNTH_DATA_DIR), "
                "\"installed\", \"source tree\" or \"missing\"")
          .c_str());
}

} // namespace hs::python
