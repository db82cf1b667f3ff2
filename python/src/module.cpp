// handsynth._handsynth: the Python binding (pybind11) of the library's array front end
// (host/job/synthesizer.h), the sampler (host/poses/sampler.h), the model's tables and the
// readers of what `generate` writes, one file per area (bind_<area>.cpp, each with its
// register function). numpy arrays in and out; the GIL is released while C++ works. The
// Python package (python/handsynth/) wraps this module; _handsynth.pyi describes it.
#include "python/src/bind_common.h"

#include "host/model/dofs.h"
#include "host/model/shape.h"
#include "host/render/keypoints.h"

namespace hs::python {

void registerDefaults(py::module_& m) {
  m.def(
      "defaults",
      [] {
        py::dict d;
        d["Synthesizer"] = synthesizerDefaults();
        d["Synthesizer.meshes"] = meshesDefaults();
        d["Synthesizer.render"] = renderDefaults();
        d["sample"] = sampleDefaults();
        d["profile_info"] = profileInfoDefaults();
        return d;
      },
      docstring("The defaults of the bound callables, from the C++ option structs "
                "(hs::SynthesizerOptions, hs::ViewOptions, hs::PoseArrays, "
                "hs::SamplerOptions, hs::SampleJobOptions) the bindings spell their defaults "
                "from; the Python package reads its defaults here. Where a signature's default "
                "is None (render's cameras, camera_setup, fit, min_pixels, camera_seed: not "
                "given), the value here is what None stands for.",
                {},
                "{callable: {argument: default}} for \"Synthesizer\" (the constructor), "
                "\"Synthesizer.meshes\", \"Synthesizer.render\", \"sample\", \"profile_info\"")
          .c_str());
}

} // namespace hs::python

PYBIND11_MODULE(_handsynth, m) {
  using namespace hs::python;
  m.doc() = "handsynth's C++ core (see the handsynth package for the documented API)";
  m.attr("__version__") = HANDSYNTH_VERSION;
  m.attr("NUM_DOFS") = hs::kNumDofs;
  m.attr("NUM_SHAPE_FACTORS") = hs::kShapeDims;
  m.attr("NUM_KEYPOINTS") = HS_NUM_JOINTS;
  registerErrors(m);
  registerRuntime(m);
  registerModel(m);
  registerIo(m);
  registerSampler(m);
  registerSynthesizer(m);
  registerDefaults(m);
}
