// handsynth._handsynth: the Python binding (pybind11) of the library's array front end
// (host/job/synthesizer.h), the sampler (host/poses/sampler.h) and the readers of what
// `generate` writes. numpy arrays in and out; the GIL is released while C++ works. The Python
// package (python/handsynth/) wraps this module; its docstrings are the user documentation.
#include "host/eval/cl_fork.h"
#include "host/eval/evaluator_factory.h"
#include "host/io/exr_io.h"
#include "host/io/png.h"
#include "host/job/sample.h"
#include "host/job/synthesizer.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/shape.h"
#include "host/poses/sampler.h"
#include "host/render/camera.h"
#include "host/render/keypoints.h"
#include "host/util/data_dir.h"
#include "host/util/error.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <cctype>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace py = pybind11;

namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

constexpr uint64_t kMaxIndex = std::numeric_limits<uint64_t>::max();

// The library's messages name the command line's flags (--views, --fit); Python callers passed
// keyword arguments: each `--flag` becomes the keyword that carries it (`views=`).
std::string pythonWording(const std::string& message) {
  static const std::map<std::string, std::string> kKeyword = {
      {"rotation", "rotation_deg"},   {"translation", "translation_mm"},
      {"dip-ratio", "dip_pip_ratio"}, {"dip-noise", "dip_noise_deg"},
      {"noise", "noise_deg"},         {"max-penetration", "max_penetration_mm"},
      {"attempts", "max_attempts"},   {"camera", "cameras"},
      {"size", "height= and width"},  {"allow-duplicate-ids", "allow_duplicate_ids"}};
  std::string out;
  for (size_t i = 0; i < message.size();) {
    const bool flag = message.compare(i, 2, "--") == 0 && i + 2 < message.size() &&
                      std::islower(static_cast<unsigned char>(message[i + 2])) &&
                      (i == 0 || !std::isalnum(static_cast<unsigned char>(message[i - 1])));
    if (!flag) {
      out += message[i++];
      continue;
    }
    size_t end = i + 2;
    while (end < message.size() &&
           (std::islower(static_cast<unsigned char>(message[end])) ||
            std::isdigit(static_cast<unsigned char>(message[end])) || message[end] == '-'))
      ++end;
    std::string name = message.substr(i + 2, end - i - 2);
    while (!name.empty() && name.back() == '-') name.pop_back(), --end;
    auto it = kKeyword.find(name);
    std::string keyword = it != kKeyword.end() ? it->second : name;
    for (char& c : keyword)
      if (c == '-') c = '_';
    out += keyword + "=";
    i = end;
  }
  return out;
}

// A warning in the caller's frame (an exception if warnings are errors there).
void warn(PyObject* category, const std::string& message) {
  if (PyErr_WarnEx(category, message.c_str(), 1) != 0) throw py::error_already_set();
}

hs::HandSide parseHand(const std::string& hand) {
  if (hand == "right") return hs::HandSide::kRight;
  if (hand == "left") return hs::HandSide::kLeft;
  if (hand == "both") return hs::HandSide::kBoth;
  throw hs::Error("hand: unknown value '" + hand + "' (right, left, both)");
}

template <typename T> py::array_t<T> newArray(const std::vector<py::ssize_t>& shape) {
  return py::array_t<T>(shape);
}

// Poses as the library takes them: (N, 26) or (26,) float32, or (N, 38) / (38,) with the 12
// shape factors after the DOFs (the .npy pose-file layout); `shapes` (N, 12) separately.
struct PoseInput {
  FloatArray poses;
  std::optional<FloatArray> shapes;
  std::vector<float> split_shapes; // shape factors taken from (N, 38) poses
  std::vector<float> split_poses;
  std::vector<std::string> ids;
  hs::PoseArrays arrays;
};

PoseInput poseInput(const py::object& poses_obj, const py::object& shapes_obj,
                    const py::object& ids_obj, size_t first_index, uint64_t side_seed) {
  PoseInput in;
  in.poses = FloatArray::ensure(poses_obj);
  if (!in.poses) throw hs::Error("poses: not convertible to a float32 array");
  const size_t width = in.poses.ndim() == 1   ? size_t(in.poses.shape(0))
                       : in.poses.ndim() == 2 ? size_t(in.poses.shape(1))
                                              : 0;
  const size_t n = in.poses.ndim() == 1 ? 1 : in.poses.ndim() == 2 ? size_t(in.poses.shape(0)) : 0;
  constexpr size_t D = hs::kNumDofs, S = hs::kShapeDims;
  if (width != D && width != D + S)
    throw hs::Error("poses: expected shape (N, " + std::to_string(D) + ") or (N, " +
                    std::to_string(D + S) + ") (DOFs, then shape factors), or one pose");
  if (n > 0 && first_index > kMaxIndex - (n - 1))
    throw hs::Error("first_index: " + std::to_string(first_index) + " + " + std::to_string(n) +
                    " poses runs past the last pose index (2**64 - 1)");
  in.arrays.count = n;
  in.arrays.first_index = first_index;
  in.arrays.side_seed = side_seed;
  in.arrays.poses = in.poses.data();
  if (width == D + S) {
    in.split_poses.resize(n * D);
    in.split_shapes.resize(n * S);
    for (size_t i = 0; i < n; ++i) {
      std::memcpy(&in.split_poses[i * D], in.poses.data() + i * (D + S), D * sizeof(float));
      std::memcpy(&in.split_shapes[i * S], in.poses.data() + i * (D + S) + D, S * sizeof(float));
    }
    in.arrays.poses = in.split_poses.data();
    in.arrays.shapes = in.split_shapes.data();
  }
  if (!shapes_obj.is_none()) {
    if (width == D + S) throw hs::Error("shapes: given twice (in poses and as shapes)");
    in.shapes = FloatArray::ensure(shapes_obj);
    if (!*in.shapes) throw hs::Error("shapes: not convertible to a float32 array");
    const size_t sn = in.shapes->ndim() == 1 ? 1 : size_t(in.shapes->shape(0));
    const size_t sw = size_t(in.shapes->shape(in.shapes->ndim() - 1));
    if (in.shapes->ndim() > 2 || sn != n || sw != S)
      throw hs::Error("shapes: expected shape (" + std::to_string(n) + ", " + std::to_string(S) +
                      ")");
    in.arrays.shapes = in.shapes->data();
  }
  if (!ids_obj.is_none()) {
    in.ids = ids_obj.cast<std::vector<std::string>>();
    if (in.ids.size() != n)
      throw hs::Error("ids: " + std::to_string(in.ids.size()) + " ids for " + std::to_string(n) +
                      " poses");
    in.arrays.ids = in.ids.data();
  }
  return in;
}

py::dict topologyArrays(const hs::Topology& topo) {
  py::dict d;
  const auto F = py::ssize_t(topo.triangle_count), V = py::ssize_t(topo.vertex_count);
  // int64: the index type torch takes (it has no uint32 indexing).
  auto faces = newArray<int64_t>({F, 3});
  std::copy(topo.indices.begin(), topo.indices.end(), faces.mutable_data());
  auto faces_left = newArray<int64_t>({F, 3});
  std::copy(topo.indices_mirrored.begin(), topo.indices_mirrored.end(), faces_left.mutable_data());
  auto parts = newArray<uint8_t>({V});
  std::memcpy(parts.mutable_data(), topo.part_ids.data(), topo.part_ids.size());
  d["faces"] = faces;
  d["faces_left"] = faces_left;
  d["part_ids"] = parts;
  return d;
}

class PySynthesizer {
public:
  PySynthesizer(const std::string& profile, int tess, const std::string& backend,
                const std::string& hand, const std::string& joint_order, bool clamp,
                int cl_device) {
    hs::SynthesizerOptions o;
    o.profile = profile;
    o.tess = tess;
    o.backend = hs::parseBackend(backend);
    o.hand = parseHand(hand);
    o.joint_order = joint_order;
    o.clamp = clamp;
    o.cl_device = cl_device;
    {
      py::gil_scoped_release release; // PoCL builds its program here
      synth_ = std::make_unique<hs::Synthesizer>(o);
    }
    warnIfForkedToTbb();
  }

  std::string backend() const { return synth_->backendName(); }
  std::string notice() const { return synth_->notice(); }
  int tess() const { return synth_->options().tess; }
  std::string profileName() const { return synth_->profile().name; }
  size_t vertexCount() const { return synth_->topology().vertex_count; }
  py::dict topology() const { return topologyArrays(synth_->topology()); }

  py::dict meshes(const py::object& poses, const py::object& shapes, const py::object& ids,
                  size_t first_index, uint64_t side_seed) {
    PoseInput in = poseInput(poses, shapes, ids, first_index, side_seed);
    const auto N = py::ssize_t(in.arrays.count), V = py::ssize_t(vertexCount());
    auto vertices = newArray<float>({N, V, 3});
    auto normals = newArray<float>({N, V, 3});
    auto left = newArray<bool>({N});
    auto keypoints = newArray<float>({N, HS_NUM_JOINTS, 3});
    hs::ArrayTargets t;
    t.first = first_index;
    t.count = in.arrays.count;
    t.vertices = vertices.mutable_data();
    t.normals = normals.mutable_data();
    t.left = reinterpret_cast<uint8_t*>(left.mutable_data());
    t.keypoints_hand = keypoints.mutable_data();
    {
      py::gil_scoped_release release;
      synth_->run(in.arrays, nullptr, t);
    }
    warnIfForkedToTbb();
    py::dict d = topology();
    d["vertices"] = vertices;
    d["normals"] = normals;
    d["left"] = left;
    d["keypoints_3d"] = keypoints;
    return d;
  }

  // The camera options as the command line takes them: `cameras` (fixed) or `views` sampled
  // ones, which alone take camera_setup, fit, min_pixels and camera_seed (None: not given).
  py::dict render(const py::object& poses, const std::optional<std::string>& cameras, int height,
                  int width, const py::object& shapes, const py::object& ids, size_t views,
                  const std::optional<std::string>& camera_setup, std::optional<double> fit,
                  std::optional<double> min_pixels, std::optional<uint64_t> camera_seed,
                  size_t first_index, uint64_t side_seed, bool meshes) {
    hs::ViewOptions v;
    if (views > 0 && cameras)
      throw hs::Error("cameras= and views= exclude each other (fixed cameras, or views= sampled "
                      "ones)");
    if (views == 0) {
      const char* given = camera_setup  ? "camera_setup"
                          : fit         ? "fit"
                          : min_pixels  ? "min_pixels"
                          : camera_seed ? "camera_seed"
                                        : nullptr;
      if (given)
        throw hs::Error(std::string(given) + "= applies to sampled cameras only: give views= "
                                             "(1..256) with it, or leave it out");
    }
    v.cameras = cameras.value_or("back");
    v.views = views;
    v.setup = camera_setup.value_or("sphere");
    v.fit = fit.value_or(0.0);
    v.min_pixels = min_pixels.value_or(0.0);
    v.camera_seed = camera_seed.value_or(0);
    v.width = width;
    v.height = height;
    if (v.width < 1 || v.height < 1 || v.width > 8192 || v.height > 8192)
      throw hs::Error("height= and width= must each be 1..8192 (got height " +
                      std::to_string(height) + ", width " + std::to_string(width) + ")");
    PoseInput in = poseInput(poses, shapes, ids, first_index, side_seed);
    const size_t k = synth_->viewCount(v);
    const auto N = py::ssize_t(in.arrays.count), K = py::ssize_t(k), H = py::ssize_t(v.height),
               W = py::ssize_t(v.width), J = py::ssize_t(HS_NUM_JOINTS),
               V = py::ssize_t(vertexCount());
    auto depth = newArray<float>({N, K, H, W});
    auto normal_maps = newArray<float>({N, K, H, W, 3});
    auto part = newArray<uint8_t>({N, K, H, W});
    auto kp3 = newArray<float>({N, J, 3});
    auto kpc = newArray<double>({N, K, J, 3});
    auto kp2 = newArray<double>({N, K, J, 2});
    auto visible = newArray<bool>({N, K, J});
    auto intrinsics = newArray<double>({N, K, 3, 3});
    auto extrinsics = newArray<double>({N, K, 4, 4});
    auto bbox = newArray<int32_t>({N, K, 4});
    auto left = newArray<bool>({N});
    py::array_t<float> vertices, normals;
    std::vector<std::string> names;
    hs::ArrayTargets t;
    t.first = first_index;
    t.count = in.arrays.count;
    t.views = k;
    t.width = v.width;
    t.height = v.height;
    t.depth = depth.mutable_data();
    t.normal_maps = normal_maps.mutable_data();
    t.part = part.mutable_data();
    t.keypoints_hand = kp3.mutable_data();
    t.keypoints_camera = kpc.mutable_data();
    t.keypoints_2d = kp2.mutable_data();
    t.visible = reinterpret_cast<uint8_t*>(visible.mutable_data());
    t.intrinsics = intrinsics.mutable_data();
    t.extrinsics = extrinsics.mutable_data();
    t.bbox = bbox.mutable_data();
    t.left = reinterpret_cast<uint8_t*>(left.mutable_data());
    t.camera_names = &names;
    if (meshes) {
      vertices = newArray<float>({N, V, 3});
      normals = newArray<float>({N, V, 3});
      t.vertices = vertices.mutable_data();
      t.normals = normals.mutable_data();
    }
    {
      py::gil_scoped_release release;
      synth_->run(in.arrays, &v, t);
    }
    warnIfForkedToTbb();
    py::dict d;
    d["depth"] = depth;
    d["normals"] = normal_maps;
    d["part"] = part;
    d["keypoints_3d"] = kp3;
    d["keypoints_camera"] = kpc;
    d["keypoints_2d"] = kp2;
    d["visible"] = visible;
    d["intrinsics"] = intrinsics;
    d["extrinsics"] = extrinsics;
    d["bbox"] = bbox;
    d["left"] = left;
    py::list camera_names;
    for (size_t i = 0; i < in.arrays.count; ++i) {
      py::list row;
      for (size_t j = 0; j < k; ++j) row.append(names[i * k + j]);
      camera_names.append(row);
    }
    d["camera_names"] = camera_names;
    if (meshes) {
      d["vertices"] = vertices;
      d["mesh_normals"] = normals;
    }
    return d;
  }

private:
  // In a process forked after OpenCL started, auto runs on oneTBB: say so once per Synthesizer.
  void warnIfForkedToTbb() {
    if (warned_fork_ || !hs::openClInheritedThroughFork() ||
        synth_->options().backend != hs::Backend::kAuto || synth_->notice().empty())
      return;
    warned_fork_ = true;
    warn(PyExc_RuntimeWarning, "handsynth.Synthesizer: " + synth_->notice());
  }

  std::unique_ptr<hs::Synthesizer> synth_;
  bool warned_fork_ = false;
};

py::dict sample(uint64_t count, const std::string& mode, uint64_t seed, uint64_t first,
                const std::string& profile, const std::string& shapes, double rotation_deg,
                double translation_mm, double max_penetration_mm, int max_attempts,
                const std::string& gestures, const py::object& weights, double noise_deg,
                size_t frames, double fps, double dip_pip_ratio, double dip_noise_deg,
                double mcp_correlation) {
  // Sample k is drawn for k in first .. first + count - 1: every k must be a 64-bit index.
  if (count > 0 && first > kMaxIndex - count)
    throw hs::Error("first: " + std::to_string(first) + " + count " + std::to_string(count) +
                    " runs past the last sample index (first + count must be at most 2**64 - 1)");
  if (count > (uint64_t(1) << 32))
    throw hs::Error("count: " + std::to_string(count) + " samples in one call (at most 2**32)");
  hs::SamplerOptions o;
  o.mode = hs::parseSampleMode(mode);
  o.seed = seed;
  o.count = first + count;
  if (o.mode == hs::SampleMode::kSequence && frames >= 1 && o.count % frames != 0)
    throw hs::Error("sampler: first + count (" + std::to_string(o.count) +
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
  if (shapes != "mean" && shapes != "sample")
    throw hs::Error("shapes: unknown value '" + shapes + "' (mean, sample)");
  o.shapes = shapes == "sample" ? hs::ShapeMode::kSample : hs::ShapeMode::kMean;
  const auto N = py::ssize_t(count);
  auto poses = newArray<float>({N, hs::kNumDofs});
  auto shape_array = newArray<float>({N, hs::kShapeDims});
  auto attempts = newArray<int32_t>({N});
  auto penetration = newArray<double>({N});
  auto unresolved = newArray<bool>({N});
  auto time_s = newArray<double>({N});
  std::vector<hs::SampleInfo> infos(count);
  {
    float* p = poses.mutable_data();
    float* s = shape_array.mutable_data();
    py::gil_scoped_release release;
    const hs::HandProfile prof = hs::loadProfile(profile);
    const hs::PoseSampler sampler(
        prof, o, max_penetration_mm > 0 ? hs::makePenetrationCheck(prof) : hs::PenetrationCheck());
    tbb::parallel_for(size_t(0), count, [&](size_t i) {
      infos[i] = sampler.draw(first + i, p + i * hs::kNumDofs, s + i * hs::kShapeDims);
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
  d["shapes"] = o.shapes == hs::ShapeMode::kSample ? py::object(shape_array) : py::none();
  d["ids"] = ids;
  d["time_s"] = o.mode == hs::SampleMode::kSequence ? py::object(time_s) : py::none();
  d["attempts"] = attempts;
  d["penetration_mm"] = penetration;
  d["unresolved"] = unresolved;
  d["first"] = first;
  d["seed"] = seed;
  return d;
}

py::dict readExrFile(const std::string& path) {
  hs::ExrImage image;
  {
    py::gil_scoped_release release;
    image = hs::readExr(path);
  }
  const auto H = py::ssize_t(image.height), W = py::ssize_t(image.width);
  py::dict channels;
  for (const hs::ExrChannel& c : image.channels) {
    switch (c.type) {
    case hs::ExrChannel::Type::kUint: {
      auto a = newArray<uint32_t>({H, W});
      std::memcpy(a.mutable_data(), c.uints.data(), c.uints.size() * 4);
      channels[py::str(c.name)] = a;
      break;
    }
    case hs::ExrChannel::Type::kHalf: {
      py::array a(py::dtype("float16"), std::vector<py::ssize_t>{H, W});
      std::memcpy(a.mutable_data(), c.halves.data(), c.halves.size() * 2);
      channels[py::str(c.name)] = a;
      break;
    }
    case hs::ExrChannel::Type::kFloat: {
      auto a = newArray<float>({H, W});
      std::memcpy(a.mutable_data(), c.floats.data(), c.floats.size() * 4);
      channels[py::str(c.name)] = a;
      break;
    }
    }
  }
  py::dict attributes;
  for (const hs::ExrAttribute& a : image.attributes) {
    switch (a.kind) {
    case hs::ExrAttribute::Kind::kDouble:
    case hs::ExrAttribute::Kind::kFloat:
      attributes[py::str(a.name)] = a.numbers[0];
      break;
    case hs::ExrAttribute::Kind::kInt:
      attributes[py::str(a.name)] = (long long)a.numbers[0];
      break;
    case hs::ExrAttribute::Kind::kString:
      attributes[py::str(a.name)] = a.text;
      break;
    case hs::ExrAttribute::Kind::kMatrix: {
      auto m = newArray<double>({4, 4});
      std::memcpy(m.mutable_data(), a.numbers.data(), 16 * sizeof(double));
      attributes[py::str(a.name)] = m;
      break;
    }
    case hs::ExrAttribute::Kind::kOther:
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
  hs::Gray16Image image;
  {
    py::gil_scoped_release release;
    image = hs::readPng16(path);
  }
  auto a = newArray<uint16_t>({py::ssize_t(image.height), py::ssize_t(image.width)});
  std::memcpy(a.mutable_data(), image.pixels.data(), image.pixels.size() * 2);
  return a;
}

py::dict profileInfo(const std::string& name) {
  const hs::HandProfile prof = hs::loadProfile(name);
  auto rest = newArray<float>({hs::kNumDofs});
  auto lo = newArray<float>({hs::kNumDofs});
  auto hi = newArray<float>({hs::kNumDofs});
  for (int i = 0; i < hs::kNumDofs; ++i) {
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
  return d;
}

std::unique_ptr<tbb::global_control> g_threads;

} // namespace

PYBIND11_MODULE(_handsynth, m) {
  m.doc() = "handsynth's C++ core (see the handsynth package for the documented API)";
  static py::exception<hs::Error> error(m, "Error", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const hs::Error& e) {
      error(pythonWording(e.what()).c_str());
    }
  });
  m.attr("__version__") = HANDSYNTH_VERSION;
  m.attr("NUM_DOFS") = hs::kNumDofs;
  m.attr("NUM_SHAPE_FACTORS") = hs::kShapeDims;
  m.attr("NUM_KEYPOINTS") = HS_NUM_JOINTS;
  m.attr("OPENCL_BUILT_IN") = hs::openClBuiltIn();
  m.def("opencl_inherited_through_fork", &hs::openClInheritedThroughFork);
  m.def("python_wording", &pythonWording, py::arg("message")); // tested directly

  m.def("dofs", [] {
    std::vector<std::pair<std::string, std::string>> out;
    for (const hs::DofInfo& d : hs::dofTable()) out.emplace_back(d.name, hs::unitName(d.unit));
    return out;
  });
  m.def("shape_factors", [] {
    std::vector<std::string> out;
    for (const auto& s : hs::shapeTable()) out.emplace_back(s.name);
    return out;
  });
  m.def("keypoint_names", [] {
    std::vector<std::string> out(hs::keypointNames().begin(), hs::keypointNames().end());
    return out;
  });
  m.def("joint_orders", [] { return hs::jointOrderNames(); });
  m.def("joint_order", [](const std::string& name) {
    const hs::JointOrder& o = hs::jointOrder(name);
    return std::vector<int>(o.begin(), o.end());
  });
  m.def("part_names", [] { return hs::partNames(); });
  m.def("profile_info", &profileInfo, py::arg("name") = "default");
  m.def("data_dir", [] { return std::make_pair(hs::dataDir(), std::string(hs::dataDirOrigin())); });
  m.def("set_num_threads", [](int n) {
    if (n < 0 || n > 1024) throw hs::Error("threads: " + std::to_string(n) + " outside 0..1024");
    g_threads.reset();
    if (n > 0)
      g_threads = std::make_unique<tbb::global_control>(
          tbb::global_control::max_allowed_parallelism, size_t(n));
  });
  m.def(
      "camera_count",
      [](const std::string& spec) { return hs::loadCameras(spec, 256, 256).size(); },
      py::arg("cameras"));
  m.def("read_exr", &readExrFile, py::arg("path"));
  m.def("read_png16", &readPng16File, py::arg("path"));
  m.def("sample", &sample, py::arg("count"), py::arg("mode") = "prior", py::arg("seed") = 0,
        py::arg("first") = 0, py::arg("profile") = "default", py::arg("shapes") = "mean",
        py::arg("rotation_deg") = 30.0, py::arg("translation_mm") = 0.0,
        py::arg("max_penetration_mm") = 1.0, py::arg("max_attempts") = 32, py::arg("gestures") = "",
        py::arg("weights") = py::none(), py::arg("noise_deg") = 5.0, py::arg("frames") = 30,
        py::arg("fps") = 30.0, py::arg("dip_pip_ratio") = 2.0 / 3.0, py::arg("dip_noise_deg") = 5.0,
        py::arg("mcp_correlation") = 0.6);

  py::class_<PySynthesizer>(m, "Synthesizer")
      .def(py::init<const std::string&, int, const std::string&, const std::string&,
                    const std::string&, bool, int>(),
           py::arg("profile") = "default", py::arg("tess") = hs::kDefaultTess,
           py::arg("backend") = "auto", py::arg("hand") = "right",
           py::arg("joint_order") = "mediapipe21", py::arg("clamp") = false,
           py::arg("cl_device") = -1)
      .def_property_readonly("backend", &PySynthesizer::backend)
      .def_property_readonly("notice", &PySynthesizer::notice)
      .def_property_readonly("tess", &PySynthesizer::tess)
      .def_property_readonly("profile", &PySynthesizer::profileName)
      .def_property_readonly("vertex_count", &PySynthesizer::vertexCount)
      .def("topology", &PySynthesizer::topology)
      .def("meshes", &PySynthesizer::meshes, py::arg("poses"), py::arg("shapes") = py::none(),
           py::arg("ids") = py::none(), py::arg("first_index") = 0, py::arg("side_seed") = 0)
      .def("render", &PySynthesizer::render, py::arg("poses"), py::arg("cameras") = py::none(),
           py::arg("height") = 256, py::arg("width") = 256, py::arg("shapes") = py::none(),
           py::arg("ids") = py::none(), py::arg("views") = 0, py::arg("camera_setup") = py::none(),
           py::arg("fit") = py::none(), py::arg("min_pixels") = py::none(),
           py::arg("camera_seed") = py::none(), py::arg("first_index") = 0,
           py::arg("side_seed") = 0, py::arg("meshes") = false);
}
