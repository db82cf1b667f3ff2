// handsynth._handsynth: the hand model's tables: DOFs, shape factors, keypoints and their
// orders, part ids, and the bundled profiles.
#include "python/src/bind_common.h"

#include "host/job/synthesizer.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/shape.h"
#include "host/render/keypoints.h"

#include <pybind11/stl.h>

#include <string>
#include <utility>
#include <vector>

namespace hs::python {

namespace {

py::dict profileInfo(const std::string& name) {
  const HandProfile prof = loadProfile(name);
  auto rest = newArray<float>({kNumDofs});
  auto lo = newArray<float>({kNumDofs});
  auto hi = newArray<float>({kNumDofs});
  for (int i = 0; i < kNumDofs; ++i) {
    rest.mutable_data()[i] = prof.rest[size_t(i)];
    lo.mutable_data()[i] = prof.limits[size_t(i)].lo;
    hi.mutable_data()[i] = prof.limits[size_t(i)].hi;
  }
  py::dict d;
  d["name"] = prof.name;
  d["origin"] = prof.origin;
  d["rest"] = rest;
  d["lower"] = lo;
  d["upper"] = hi;
  py::list coupled; // the coupled limits (HandProfile::coupled), as in the profile file
  for (const CoupledLimit& c : prof.coupled) {
    py::dict item;
    item["dof"] = dofTable()[size_t(c.dof)].name;
    item["by"] = dofTable()[size_t(c.by)].name;
    item["upper"] = c.points;
    coupled.append(item);
  }
  d["coupled"] = coupled;
  return d;
}

} // namespace

py::dict profileInfoDefaults() {
  py::dict d;
  d["name"] = SynthesizerOptions{}.profile; // the profile a Synthesizer loads by default
  return d;
}

void registerModel(py::module_& m) {
  m.def(
      "dofs",
      [] {
        std::vector<std::pair<std::string, std::string>> out;
        for (const DofInfo& d : dofTable()) out.emplace_back(d.name, unitName(d.unit));
        return out;
      },
      docstring("The pose values in canonical order (the columns of a pose array).", {},
                "a list of (name, unit) pairs, unit \"deg\" or \"mm\"")
          .c_str());
  m.def(
      "shape_factors",
      [] {
        std::vector<std::string> out;
        for (const auto& s : shapeTable()) out.emplace_back(s.name);
        return out;
      },
      docstring("The hand-shape factors in canonical order (the columns of a shapes array).", {},
                "a list of names")
          .c_str());
  m.def(
      "keypoint_names",
      [] { return std::vector<std::string>(keypointNames().begin(), keypointNames().end()); },
      docstring("The keypoints in MediaPipe order (every keypoint array's default order).", {},
                "a list of names")
          .c_str());
  m.def(
      "joint_orders", [] { return jointOrderNames(); },
      docstring("The names of the keypoint orders a Synthesizer's joint_order takes.", {},
                "a list of names")
          .c_str());
  m.def(
      "joint_order",
      [](const std::string& name) {
        const JointOrder& o = jointOrder(name);
        return std::vector<int>(o.begin(), o.end());
      },
      py::arg("name"),
      docstring("A keypoint order: output index k holds MediaPipe keypoint order[k].",
                {{"name", "one of joint_orders() (handsynth.Error otherwise)"}},
                "a list of MediaPipe indices")
          .c_str());
  m.def(
      "part_names", [] { return partNames(); },
      docstring("The part-id table of part maps and mesh part ids (0 is the background).", {},
                "a list of names, indexed by part id")
          .c_str());
  const py::dict d = profileInfoDefaults();
  m.def("profile_info", &profileInfo, py::arg("name") = d["name"].cast<std::string>(),
        docstring("A hand profile's rest pose and joint limits.",
                  {{"name", "a bundled profile's name or a profile .json path"}},
                  "a dict: name, origin (the file read), rest, lower, upper ((26,) float32, "
                  "file units: degrees, mm), coupled (a list of dicts dof, by, upper: dof's "
                  "upper limit at by's values, [(by, upper), ...], linear between)")
            .c_str());
}

} // namespace hs::python
