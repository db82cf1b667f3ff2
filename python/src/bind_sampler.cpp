// handsynth._handsynth: the pose sampler (host/poses/sampler.h) as `handsynth sample` runs it.
#include "python/src/bind_common.h"

#include "host/job/sample.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/shape.h"
#include "host/poses/sampler.h"
#include "host/util/error.h"

#include <pybind11/stl.h>

#include <tbb/parallel_for.h>

#include <map>
#include <string>
#include <vector>

namespace hs::python {

namespace {

py::dict sample(uint64_t count, const std::string& mode, uint64_t seed, uint64_t first,
                const std::string& profile, const std::string& shapes, double rotation_deg,
                double translation_mm, double max_penetration_mm, int max_attempts,
                const std::string& gestures, const py::object& weights, double noise_deg,
                size_t frames, double fps, double dip_pip_ratio, double dip_noise_deg,
                double mcp_correlation) {
  // Sample k is drawn for k in first .. first + count - 1: every k must be a 64-bit index.
  if (count > 0 && first > kMaxIndex - count)
    throw Error("first: " + std::to_string(first) + " + count " + std::to_string(count) +
                " runs past the last sample index (first + count must be at most 2**64 - 1)");
  if (count > (uint64_t(1) << 32))
    throw Error("count: " + std::to_string(count) + " samples in one call (at most 2**32)");
  SamplerOptions o;
  o.mode = parseSampleMode(mode);
  o.seed = seed;
  o.count = first + count;
  if (o.mode == SampleMode::kSequence && frames >= 1 && o.count % frames != 0)
    throw Error("sampler: first + count (" + std::to_string(o.count) +
                ") must be a multiple of frames= (" + std::to_string(frames) +
                "): whole sequences only");
  o.rotation_deg = rotation_deg;
  o.translation_mm = translation_mm;
  o.max_penetration_mm = max_penetration_mm;
  o.max_attempts = max_attempts;
  o.gestures_path = gestures;
  if (!weights.is_none())
    for (const auto& [name, w] : weights.cast<std::map<std::string, double>>())
      o.weights.emplace_back(name, w);
  o.noise_deg = noise_deg;
  o.frames = frames;
  o.fps = fps;
  o.dip_pip_ratio = dip_pip_ratio;
  o.dip_noise_deg = dip_noise_deg;
  o.mcp_correlation = mcp_correlation;
  o.shapes = parseShapeMode(shapes);
  const auto N = py::ssize_t(count);
  auto poses = newArray<float>({N, kNumDofs});
  auto shape_array = newArray<float>({N, kShapeDims});
  auto attempts = newArray<int32_t>({N});
  auto penetration = newArray<double>({N});
  auto unresolved = newArray<bool>({N});
  auto time_s = newArray<double>({N});
  std::vector<SampleInfo> infos(count);
  {
    float* p = poses.mutable_data();
    float* s = shape_array.mutable_data();
    py::gil_scoped_release release;
    const HandProfile prof = loadProfile(profile);
    const PoseSampler sampler(
        prof, o, max_penetration_mm > 0 ? makePenetrationCheck(prof) : PenetrationCheck());
    tbb::parallel_for(size_t(0), count, [&](size_t i) {
      infos[i] = sampler.draw(first + i, p + i * kNumDofs, s + i * kShapeDims);
    });
  }
  py::list ids;
  for (size_t i = 0; i < count; ++i) {
    ids.append(infos[i].id);
    attempts.mutable_data()[i] = infos[i].attempts;
    penetration.mutable_data()[i] = infos[i].penetration;
    unresolved.mutable_data()[i] = infos[i].unresolved;
    time_s.mutable_data()[i] = infos[i].time_s;
  }
  py::dict d;
  d["poses"] = poses;
  d["shapes"] = o.shapes == ShapeMode::kSample ? py::object(shape_array) : py::none();
  d["ids"] = ids;
  d["time_s"] = o.mode == SampleMode::kSequence ? py::object(time_s) : py::none();
  d["attempts"] = attempts;
  d["penetration_mm"] = penetration;
  d["unresolved"] = unresolved;
  d["first"] = first;
  d["seed"] = seed;
  return d;
}

} // namespace

py::dict sampleDefaults() {
  const SamplerOptions o;
  py::dict d;
  d["mode"] = sampleModeName(o.mode);
  d["seed"] = o.seed;
  d["first"] = uint64_t(0); // no struct: the sampler draws k from 0, a range starts anywhere
  d["profile"] = SampleJobOptions{}.profile;
  d["shapes"] = shapeModeName(o.shapes);
  d["rotation_deg"] = o.rotation_deg;
  d["translation_mm"] = o.translation_mm;
  d["max_penetration_mm"] = o.max_penetration_mm;
  d["max_attempts"] = o.max_attempts;
  d["gestures"] = o.gestures_path;
  d["weights"] = o.weights.empty() ? py::none() : py::cast(o.weights);
  d["noise_deg"] = o.noise_deg;
  d["frames"] = o.frames;
  d["fps"] = o.fps;
  d["dip_pip_ratio"] = o.dip_pip_ratio;
  d["dip_noise_deg"] = o.dip_noise_deg;
  d["mcp_correlation"] = o.mcp_correlation;
  return d;
}

void registerSampler(py::module_& m) {
  const py::dict d = sampleDefaults();
  m.def(
      "sample", &sample, py::arg("count"), argFrom(d, "mode"), argFrom(d, "seed"),
      argFrom(d, "first"), argFrom(d, "profile"), argFrom(d, "shapes"), argFrom(d, "rotation_deg"),
      argFrom(d, "translation_mm"), argFrom(d, "max_penetration_mm"), argFrom(d, "max_attempts"),
      argFrom(d, "gestures"), argFrom(d, "weights"), argFrom(d, "noise_deg"), argFrom(d, "frames"),
      argFrom(d, "fps"), argFrom(d, "dip_pip_ratio"), argFrom(d, "dip_noise_deg"),
      argFrom(d, "mcp_correlation"),
      docstring("Draws samples first .. first + count - 1 of `seed` with the sampler of "
                "`handsynth sample` (sample k depends only on (seed, k)). The defaults are the "
                "sampler's own (hs::SamplerOptions).",
                {{"count", "number of samples, at most 2**32"},
                 {"mode", "\"uniform\", \"prior\", \"gestures\" or \"sequence\""},
                 {"seed", "the sampler's seed"},
                 {"first", "index of the first sample (first + count <= 2**64 - 1)"},
                 {"profile", "the hand profile whose limits the poses respect"},
                 {"shapes", "\"mean\" (no shapes returned) or \"sample\" (a shape per sample)"},
                 {"rotation_deg", "global rotations uniform in +-rotation_deg"},
                 {"translation_mm", "global translations uniform in +-translation_mm"},
                 {"max_penetration_mm", "redraw poses whose fingers interpenetrate by more (<= 0: "
                                        "no check)"},
                 {"max_attempts", "draws per sample before one is kept unresolved"},
                 {"gestures", "a gesture CSV (empty: the bundled data/gestures.csv)"},
                 {"weights", "{gesture name: weight} (None: every weight 1)"},
                 {"noise_deg", "gestures, sequence: per-DOF noise, uniform in +-noise_deg"},
                 {"frames", "sequence: frames per sequence (first + count a multiple of it)"},
                 {"fps", "sequence: frames per second (time_s)"},
                 {"dip_pip_ratio", "prior: DIP flexion = dip_pip_ratio x PIP flexion"},
                 {"dip_noise_deg", "prior: DIP noise, uniform in +-dip_noise_deg"},
                 {"mcp_correlation", "prior: correlation of neighbouring MCP flexions, [0, 1)"}},
                "a dict: poses (count, 26) float32, shapes (count, 12) float32 or None, ids, "
                "time_s (count,) or None, attempts, penetration_mm, unresolved, first, seed")
          .c_str());
}

} // namespace hs::python
