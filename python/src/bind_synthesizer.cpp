// handsynth._handsynth: the array front end (host/job/synthesizer.h): meshes and rendered
// views of poses given as numpy arrays, by `generate`'s own pipeline. The GIL is released
// while C++ works.
#include "python/src/bind_common.h"

#include "host/eval/cl_fork.h"
#include "host/eval/evaluator_factory.h"
#include "host/job/run_spec.h"
#include "host/job/synthesizer.h"
#include "host/model/dofs.h"
#include "host/model/shape.h"
#include "host/render/arm.h"
#include "host/render/background.h"
#include "host/render/camera.h"
#include "host/render/keypoints.h"
#include "host/render/penetration.h"
#include "host/render/scene_object.h"
#include "host/sensor/sensor.h"
#include "host/util/error.h"

#include <pybind11/stl.h>

#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace hs::python {

namespace {

// The name parseBackend takes for `backend` (backendNames(), in enum order).
const char* backendName(Backend backend) {
  return backendNames()[size_t(backend)].c_str();
}

// Poses as the library takes them: (N, 26) or (26,) float32, or (N, 38) / (38,) with the 12
// shape factors after the DOFs (the .npy pose-file layout); `shapes` (N, 12) separately.
struct PoseInput {
  FloatArray poses;
  std::optional<FloatArray> shapes;
  std::vector<float> split_shapes; // shape factors taken from (N, 38) poses
  std::vector<float> split_poses;
  std::vector<std::string> ids;
  PoseArrays arrays;
};

PoseInput poseInput(const py::object& poses_obj, const py::object& shapes_obj,
                    const py::object& ids_obj, size_t first_index, uint64_t side_seed) {
  PoseInput in;
  in.poses = FloatArray::ensure(poses_obj);
  if (!in.poses) throw Error("poses: not convertible to a float32 array");
  const size_t width = in.poses.ndim() == 1   ? size_t(in.poses.shape(0))
                       : in.poses.ndim() == 2 ? size_t(in.poses.shape(1))
                                              : 0;
  const size_t n = in.poses.ndim() == 1 ? 1 : in.poses.ndim() == 2 ? size_t(in.poses.shape(0)) : 0;
  constexpr size_t D = kNumDofs, S = kShapeDims;
  if (width != D && width != D + S)
    throw Error("poses: expected shape (N, " + std::to_string(D) + ") or (N, " +
                std::to_string(D + S) + ") (DOFs, then shape factors), or one pose");
  if (n > 0 && first_index > kMaxIndex - (n - 1))
    throw Error("first_index: " + std::to_string(first_index) + " + " + std::to_string(n) +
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
    if (width == D + S) throw Error("shapes: given twice (in poses and as shapes)");
    in.shapes = FloatArray::ensure(shapes_obj);
    if (!*in.shapes) throw Error("shapes: not convertible to a float32 array");
    const size_t sn = in.shapes->ndim() == 1 ? 1 : size_t(in.shapes->shape(0));
    const size_t sw = size_t(in.shapes->shape(in.shapes->ndim() - 1));
    if (in.shapes->ndim() > 2 || sn != n || sw != S)
      throw Error("shapes: expected shape (" + std::to_string(n) + ", " + std::to_string(S) + ")");
    in.arrays.shapes = in.shapes->data();
  }
  if (!ids_obj.is_none()) {
    in.ids = ids_obj.cast<std::vector<std::string>>();
    if (in.ids.size() != n)
      throw Error("ids: " + std::to_string(in.ids.size()) + " ids for " + std::to_string(n) +
                  " poses");
    in.arrays.ids = in.ids.data();
  }
  return in;
}

py::dict topologyArrays(const Topology& topo) {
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

// The penetration arrays of a call when asked (penetration=True): filled by the array sink.
struct Penetrations {
  py::array_t<double> depth;
  py::array_t<int8_t> bodies;
  bool asked;
  Penetrations(py::ssize_t n, bool asked_, ArrayTargets& t) : asked(asked_) {
    if (!asked) return;
    depth = newArray<double>({n});
    bodies = newArray<int8_t>({n, 2});
    t.penetration_mm = depth.mutable_data();
    t.penetration_bodies = bodies.mutable_data();
  }
  void into(py::dict& d) const {
    if (!asked) return;
    d["penetration_mm"] = depth;
    d["penetration_bodies"] = bodies;
  }
};

class PySynthesizer {
public:
  PySynthesizer(const std::string& profile, int tess, const std::string& backend,
                const std::string& hand, const std::string& joint_order, bool clamp,
                int cl_device) {
    SynthesizerOptions o;
    o.profile = profile;
    o.tess = tess;
    o.backend = parseBackend(backend);
    o.hand = parseHand(hand);
    o.joint_order = joint_order;
    o.clamp = clamp;
    o.cl_device = cl_device;
    {
      py::gil_scoped_release release; // PoCL builds its program here
      synth_ = std::make_unique<Synthesizer>(o);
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
                  size_t first_index, uint64_t side_seed, bool penetration) {
    PoseInput in = poseInput(poses, shapes, ids, first_index, side_seed);
    const auto N = py::ssize_t(in.arrays.count), V = py::ssize_t(vertexCount());
    auto vertices = newArray<float>({N, V, 3});
    auto normals = newArray<float>({N, V, 3});
    auto left = newArray<bool>({N});
    auto keypoints = newArray<float>({N, HS_NUM_JOINTS, 3});
    ArrayTargets t;
    t.first = first_index;
    t.count = in.arrays.count;
    t.vertices = vertices.mutable_data();
    t.normals = normals.mutable_data();
    t.left = reinterpret_cast<uint8_t*>(left.mutable_data());
    t.keypoints_hand = keypoints.mutable_data();
    Penetrations pen(N, penetration, t);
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
    pen.into(d);
    return d;
  }

  // The camera options as the command line takes them: `cameras` (fixed) or `views` sampled
  // ones, which alone take camera_setup, fit, min_pixels and camera_seed (None: not given,
  // ViewOptions' default).
  py::dict render(const py::object& poses, const std::optional<std::string>& cameras, int height,
                  int width, const py::object& shapes, const py::object& ids, size_t views,
                  const std::optional<std::string>& camera_setup, std::optional<double> fit,
                  std::optional<double> min_pixels, std::optional<uint64_t> camera_seed,
                  size_t first_index, uint64_t side_seed, bool meshes, bool penetration,
                  const std::optional<std::string>& sensor_spec, uint64_t sensor_seed,
                  const std::string& background_name, const std::string& arm_name,
                  const std::string& object_name, bool grasp, int hands) {
    ViewOptions v;
    const ObjectKind object = parseObjectKind(object_name);
    const BackgroundSpec background = loadBackground(background_name);
    const ArmKind arm = parseArm(arm_name);
    // The sensor (a name or a sensor file), read before anything is rendered.
    const SensorModel sensor = loadSensor(sensor_spec.value_or("ideal"));
    if (views > 0 && cameras)
      throw Error("cameras= and views= exclude each other (fixed cameras, or views= sampled "
                  "ones)");
    if (views == 0) {
      const char* given = camera_setup  ? "camera_setup"
                          : fit         ? "fit"
                          : min_pixels  ? "min_pixels"
                          : camera_seed ? "camera_seed"
                                        : nullptr;
      if (given)
        throw Error(std::string(given) + "= applies to sampled cameras only: give views= "
                                         "(1..256) with it, or leave it out");
    }
    v.cameras = cameras.value_or(v.cameras);
    v.views = views;
    v.setup = camera_setup.value_or(v.setup);
    v.fit = fit.value_or(v.fit);
    v.min_pixels = min_pixels.value_or(v.min_pixels);
    v.camera_seed = camera_seed.value_or(v.camera_seed);
    v.width = width;
    v.height = height;
    if (v.width < 1 || v.height < 1 || v.width > 8192 || v.height > 8192)
      throw Error("height= and width= must each be 1..8192 (got height " + std::to_string(height) +
                  ", width " + std::to_string(width) + ")");
    PoseInput in = poseInput(poses, shapes, ids, first_index, side_seed);
    const size_t k = synth_->viewCount(v);
    const auto N = py::ssize_t(in.arrays.count), K = py::ssize_t(k), H = py::ssize_t(v.height),
               W = py::ssize_t(v.width), J = py::ssize_t(HS_NUM_JOINTS) * (hands == 2 ? 2 : 1),
               V = py::ssize_t(vertexCount());
    auto depth = newArray<float>({N, K, H, W});
    py::array_t<float> depth_sensor;
    if (!sensor.ideal()) depth_sensor = newArray<float>({N, K, H, W});
    auto normal_maps = newArray<float>({N, K, H, W, 3});
    auto part = newArray<uint8_t>({N, K, H, W});
    const bool with_object = object != ObjectKind::kNone;
    py::array_t<uint8_t> part_amodal;
    py::array_t<int8_t> object_kind, object_placement;
    py::array_t<double> object_size, object_centre, object_rotation, object_clearance;
    py::array_t<double> object_contacts, object_gaps;
    py::array_t<bool> object_touching;
    py::array_t<float> grasp_dofs;
    if (with_object) {
      part_amodal = newArray<uint8_t>({N, K, H, W});
      object_kind = newArray<int8_t>({N});
      object_placement = newArray<int8_t>({N});
      object_size = newArray<double>({N, 3});
      object_centre = newArray<double>({N, 3});
      object_rotation = newArray<double>({N, 3, 3});
      object_clearance = newArray<double>({N});
      if (grasp) {
        object_contacts = newArray<double>({N, 5, 3});
        object_gaps = newArray<double>({N, 5});
        object_touching = newArray<bool>({N, 5});
        grasp_dofs = newArray<float>({N, py::ssize_t(kNumDofs)});
      }
    }
    auto kp3 = newArray<float>({N, J, 3});
    auto kpc = newArray<double>({N, K, J, 3});
    auto kp2 = newArray<double>({N, K, J, 2});
    auto visible = newArray<bool>({N, K, J});
    auto intrinsics = newArray<double>({N, K, 3, 3});
    auto extrinsics = newArray<double>({N, K, 4, 4});
    auto bbox = newArray<int32_t>({N, K, 4});
    py::array_t<int32_t> bbox_left;
    py::array_t<float> second_dofs;
    py::array_t<int8_t> second_arrangement;
    if (hands == 2) {
      bbox_left = newArray<int32_t>({N, K, 4});
      second_dofs = newArray<float>({N, py::ssize_t(kNumDofs)});
      second_arrangement = newArray<int8_t>({N});
    }
    auto left = newArray<bool>({N});
    py::array_t<float> vertices, normals;
    std::vector<std::string> names;
    ArrayTargets t;
    t.first = first_index;
    t.count = in.arrays.count;
    t.views = k;
    t.width = v.width;
    t.height = v.height;
    t.depth = depth.mutable_data();
    if (!sensor.ideal()) t.depth_sensor = depth_sensor.mutable_data();
    t.normal_maps = normal_maps.mutable_data();
    t.part = part.mutable_data();
    if (with_object) {
      t.part_amodal = part_amodal.mutable_data();
      t.object_kind = object_kind.mutable_data();
      t.object_placement = object_placement.mutable_data();
      t.object_size = object_size.mutable_data();
      t.object_centre = object_centre.mutable_data();
      t.object_rotation = object_rotation.mutable_data();
      t.object_clearance = object_clearance.mutable_data();
      if (grasp) {
        t.object_contacts = object_contacts.mutable_data();
        t.object_gaps = object_gaps.mutable_data();
        t.object_touching = reinterpret_cast<uint8_t*>(object_touching.mutable_data());
        t.grasp_dofs = grasp_dofs.mutable_data();
      }
    }
    t.keypoints_hand = kp3.mutable_data();
    t.keypoints_camera = kpc.mutable_data();
    t.keypoints_2d = kp2.mutable_data();
    t.visible = reinterpret_cast<uint8_t*>(visible.mutable_data());
    t.intrinsics = intrinsics.mutable_data();
    t.extrinsics = extrinsics.mutable_data();
    t.bbox = bbox.mutable_data();
    t.hands = hands == 2 ? 2 : 1;
    if (hands == 2) {
      t.bbox_left = bbox_left.mutable_data();
      t.second_dofs = second_dofs.mutable_data();
      t.second_arrangement = second_arrangement.mutable_data();
    }
    t.left = reinterpret_cast<uint8_t*>(left.mutable_data());
    t.camera_names = &names;
    if (meshes) {
      vertices = newArray<float>({N, V, 3});
      normals = newArray<float>({N, V, 3});
      t.vertices = vertices.mutable_data();
      t.normals = normals.mutable_data();
    }
    Penetrations pen(N, penetration, t);
    {
      py::gil_scoped_release release;
      synth_->run(in.arrays, &v, t, &sensor, sensor_seed, background, arm, object, grasp, hands);
    }
    warnIfForkedToTbb();
    py::dict d;
    d["depth"] = depth;
    if (!sensor.ideal()) {
      d["depth_sensor"] = depth_sensor;
      d["valid"] = depth_sensor.attr("__gt__")(0.0f);
    }
    d["normals"] = normal_maps;
    d["part"] = part;
    if (with_object) {
      d["part_amodal"] = part_amodal;
      py::list kinds, placements;
      for (py::ssize_t i = 0; i < N; ++i) {
        kinds.append(objectKindNames()[size_t(object_kind.at(i))]);
        placements.append(objectPlacementNames()[size_t(object_placement.at(i))]);
      }
      d["object_kind"] = kinds;
      d["object_placement"] = placements;
      d["object_size"] = object_size;
      d["object_centre"] = object_centre;
      d["object_rotation"] = object_rotation;
      d["object_clearance"] = object_clearance;
      if (grasp) {
        d["poses"] = grasp_dofs;
        d["contacts"] = object_contacts;
        d["contact_gaps"] = object_gaps;
        d["touching"] = object_touching;
      }
    }
    if (hands == 2) {
      d["bbox_left"] = bbox_left;
      d["second_poses"] = second_dofs;
      py::list arrangements;
      for (py::ssize_t i = 0; i < N; ++i)
        arrangements.append(handArrangementNames()[size_t(second_arrangement.at(i))]);
      d["second_arrangement"] = arrangements;
    }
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
    pen.into(d);
    return d;
  }

private:
  // In a process forked after OpenCL started, auto runs on oneTBB: say so once per Synthesizer.
  void warnIfForkedToTbb() {
    if (warned_fork_ || !openClInheritedThroughFork() ||
        synth_->options().backend != Backend::kAuto || synth_->notice().empty())
      return;
    warned_fork_ = true;
    warn(PyExc_RuntimeWarning, "handsynth.Synthesizer: " + synth_->notice());
  }

  std::unique_ptr<Synthesizer> synth_;
  bool warned_fork_ = false;
};

// The argument docs render and meshes share.
const ArgDoc kPosesDoc = {"poses", "(N, 26) or (26,) float32 DOFs in file units (degrees, "
                                   "mm; handsynth.dofs()), or (N, 38) with the 12 shape "
                                   "factors after them"};
const ArgDoc kShapesDoc = {"shapes", "(N, 12) shape factors (None: the mean shape)"};
const ArgDoc kIdsDoc = {"ids", "N pose ids (str; None: the index)"};
const ArgDoc kFirstIndexDoc = {"first_index", "global index of pose 0 (pose i has "
                                              "first_index + i: sampled cameras and "
                                              "hand=\"both\" depend on it)"};
const ArgDoc kSideSeedDoc = {"side_seed", "hand=\"both\": the seed of the per-pose side "
                                          "(generate's sampler seed)"};
const ArgDoc kPenetrationDoc = {"penetration", "also measure how deep one part of the hand "
                                               "reaches into another (the manifest's "
                                               "penetration_mm)"};
const char* const kPenetrationResult =
    "penetration_mm (N,) float64 (unrounded; the manifest rounds it to 0.01 mm) and "
    "penetration_bodies (N, 2) int8 (the bodies of the inner and outer part: an index into "
    "body_names(), the same twice for a fold within one body; -1 -1 when none)";

} // namespace

py::dict synthesizerDefaults() {
  const SynthesizerOptions o;
  py::dict d;
  d["profile"] = o.profile;
  d["tess"] = o.tess;
  d["backend"] = backendName(o.backend);
  d["hand"] = handName(o.hand);
  d["joint_order"] = o.joint_order;
  d["clamp"] = o.clamp;
  d["cl_device"] = o.cl_device;
  return d;
}

py::dict meshesDefaults() {
  const PoseArrays p;
  py::dict d;
  d["shapes"] = py::none(); // PoseArrays' null shapes: the mean shape
  d["ids"] = py::none();    // null ids: the index
  d["first_index"] = p.first_index;
  d["side_seed"] = p.side_seed;
  d["penetration"] = false; // null ArrayTargets::penetration_*: not measured
  return d;
}

py::dict renderDefaults() {
  const ViewOptions v;
  py::dict d = meshesDefaults();
  // cameras, camera_setup, fit, min_pixels and camera_seed are None in the signature (not
  // given: the binding checks which apply); None stands for these values.
  d["cameras"] = v.cameras;
  d["height"] = v.height;
  d["width"] = v.width;
  d["views"] = v.views;
  d["camera_setup"] = v.setup;
  d["fit"] = v.fit;
  d["min_pixels"] = v.min_pixels;
  d["camera_seed"] = v.camera_seed;
  d["meshes"] = false; // no struct: whether to fill ArrayTargets' vertex arrays too
  // None in the signature: no sensor (RunSpec's default model); the seed as generate's.
  d["sensor"] = RunSpec().sensor.name;
  d["sensor_seed"] = RunSpec().sensor_seed;
  d["background"] = RunSpec().background.name;
  d["arm"] = armNames()[size_t(RunSpec().arm)];
  d["object"] = objectKindNames()[size_t(RunSpec().object)];
  d["grasp"] = RunSpec().grasp;
  d["hands"] = RunSpec().hands;
  return d;
}

namespace {

// A default as Python prints it.
template <typename T> std::string repr(T value) {
  return py::repr(py::cast(value));
}

} // namespace

void registerSynthesizer(py::module_& m) {
  const py::dict s = synthesizerDefaults(), r = renderDefaults(), md = meshesDefaults();
  const ViewOptions v;
  py::class_<PySynthesizer>(m, "Synthesizer",
                            "Meshes and rendered views of poses by generate's own pipeline "
                            "(hs::Synthesizer). One call at a time per object.")
      .def(py::init<const std::string&, int, const std::string&, const std::string&,
                    const std::string&, bool, int>(),
           argFrom(s, "profile"), argFrom(s, "tess"), argFrom(s, "backend"), argFrom(s, "hand"),
           argFrom(s, "joint_order"), argFrom(s, "clamp"), argFrom(s, "cl_device"),
           docstring("Loads the profile and makes the evaluator (the defaults are "
                     "hs::SynthesizerOptions').",
                     {{"profile", "a bundled profile's name or a profile .json path"},
                      {"tess", "tessellation T (each patch T x T quads)"},
                      {"backend", "\"auto\" (OpenCL if usable, else oneTBB; notice says "
                                  "which), \"opencl\", \"tbb\" or \"serial\""},
                      {"hand", "\"right\", \"left\" (mirrored) or \"both\" (per pose, from "
                               "side_seed and the pose index)"},
                      {"joint_order", "the keypoint order of the outputs (joint_orders())"},
                      {"clamp", "clamp out-of-limit values (else handsynth.Error naming row "
                                "and column)"},
                      {"cl_device", "OpenCL device number (-1: the first usable)"}})
               .c_str())
      .def_property_readonly("backend", &PySynthesizer::backend,
                             "The back end in use (\"opencl\", \"tbb\" or \"serial\").")
      .def_property_readonly("notice", &PySynthesizer::notice,
                             "Why backend \"auto\" chose what it did (empty otherwise).")
      .def_property_readonly("tess", &PySynthesizer::tess, "The tessellation T.")
      .def_property_readonly("profile", &PySynthesizer::profileName, "The loaded profile's name.")
      .def_property_readonly("vertex_count", &PySynthesizer::vertexCount,
                             "Vertices V of each mesh.")
      .def("topology", &PySynthesizer::topology,
           docstring("The meshes' connectivity (the same for every pose).", {},
                     "a dict: faces (F, 3) int64 (right hand), faces_left (F, 3) int64 "
                     "(mirrored winding), part_ids (V,) uint8")
               .c_str())
      .def(
          "meshes", &PySynthesizer::meshes, py::arg("poses"), argFrom(md, "shapes"),
          argFrom(md, "ids"), argFrom(md, "first_index"), argFrom(md, "side_seed"),
          argFrom(md, "penetration"),
          docstring("Posed meshes of the poses.",
                    {kPosesDoc, kShapesDoc, kIdsDoc, kFirstIndexDoc, kSideSeedDoc, kPenetrationDoc},
                    "a dict: vertices, normals (N, V, 3) float32 mm, left (N,) bool, "
                    "keypoints_3d (N, 21, 3) float32, and topology()'s arrays; with "
                    "penetration=True " +
                        std::string(kPenetrationResult))
              .c_str())
      .def("render", &PySynthesizer::render, py::arg("poses"), py::arg("cameras") = py::none(),
           argFrom(r, "height"), argFrom(r, "width"), argFrom(r, "shapes"), argFrom(r, "ids"),
           argFrom(r, "views"), py::arg("camera_setup") = py::none(), py::arg("fit") = py::none(),
           py::arg("min_pixels") = py::none(), py::arg("camera_seed") = py::none(),
           argFrom(r, "first_index"), argFrom(r, "side_seed"), argFrom(r, "meshes"),
           argFrom(r, "penetration"), py::arg("sensor") = py::none(), argFrom(r, "sensor_seed"),
           argFrom(r, "background"), argFrom(r, "arm"), argFrom(r, "object"), argFrom(r, "grasp"),
           argFrom(r, "hands"),
           docstring(
               "Rendered views of the poses: fixed cameras, or views= sampled ones per pose.",
               {kPosesDoc,
                {"cameras", "fixed cameras: a preset, \"all\", a comma list or a camera file "
                            "(None: \"" +
                                v.cameras + "\"); not with views="},
                {"height", "image height in pixels, 1..8192"},
                {"width", "image width in pixels, 1..8192"},
                kShapesDoc,
                kIdsDoc,
                {"views", "0: fixed cameras; 1..256: that many sampled cameras per pose"},
                {"camera_setup", "views=: \"sphere\", \"egocentric\", \"desk\" or "
                                 "\"third-person\" (None: \"" +
                                     v.setup + "\")"},
                {"fit", "views=: frame each view so the keypoints span this fraction of "
                        "min(height, width) (0 = off; None: " +
                            repr(v.fit) + ")"},
                {"min_pixels", "views=: redraw views whose keypoints span fewer pixels (None: " +
                                   repr(v.min_pixels) + ")"},
                {"camera_seed", "views=: the cameras' seed (None: " + repr(v.camera_seed) +
                                    "; generate's is the run's seed)"},
                kFirstIndexDoc,
                kSideSeedDoc,
                {"meshes", "also return the posed meshes (vertices, mesh_normals)"},
                kPenetrationDoc,
                {"sensor", "a depth sensor model applied to every view (a name: \"kinect-v1\", "
                           "\"kinect-azure\", \"realsense-d435\", \"nguyen\"; or a sensor "
                           "file; None or \"ideal\": none), as generate --sensor"},
                {"sensor_seed", "the seed of the sensor noise and the background's placement "
                                "(generate's --sensor-seed)"},
                {"background", "a surface behind or under the hand in every view: \"none\", "
                               "\"plane\", \"wall\" or \"table\" (its pixels part id "
                               "part_names() has none for: one past the last), as generate "
                               "--background"},
                {"arm", "the arm in the views: \"long\" (the forearm continued out of the "
                        "frame), \"stub\" (the profile's forearm and its end dome) or "
                        "\"auto\" (long with views=, stub with fixed cameras), as generate "
                        "--arm"},
                {"object", "an object in every pose's scene: \"none\", \"sphere\", "
                           "\"cylinder\", \"box\", \"capsule\" or \"mixed\", placed from "
                           "sensor_seed, as generate --object"},
                {"grasp", "with object=: close the fingers onto it, as generate --grasp"},
                {"hands", "2: a second hand, a left one, beside every pose's (placed from "
                          "sensor_seed), as generate --hands 2"}},
               "a dict: depth (N, K, H, W) float32 mm (+inf background), normals (N, K, H, "
               "W, 3), part (N, K, H, W) uint8, keypoints_3d (N, 21, 3), keypoints_camera (N, "
               "K, 21, 3), keypoints_2d (N, K, 21, 2), visible (N, K, 21), intrinsics (N, K, "
               "3, 3), extrinsics (N, K, 4, 4), bbox (N, K, 4) int32, left (N,), camera_names "
               "(N lists of K), with a sensor depth_sensor (N, K, H, W) float32 mm (0 "
               "invalid) and valid (N, K, H, W) bool, with meshes=True vertices and "
               "mesh_normals, with an object part_amodal (N, K, H, W) uint8 (the hand alone), "
               "object_kind and object_placement (N names), object_size (N, 3), "
               "object_centre (N, 3), object_rotation (N, 3, 3), object_clearance (N,), with "
               "grasp=True poses (N, 26) float32 (the closed poses), contacts (N, 5, 3), "
               "contact_gaps (N, 5) and touching (N, 5) bool (thumb .. little), with hands=2 "
               "42 keypoints (the right hand's 21, then the left's), bbox_left (N, K, 4), "
               "second_poses (N, 26) and second_arrangement (N names), with "
               "penetration=True " +
                   std::string(kPenetrationResult))
               .c_str());
  m.def(
      "body_names",
      [] {
        std::vector<std::string> names;
        for (int b = 0; b < kNumBodies; ++b) names.push_back(penetrationBodyName(b));
        return names;
      },
      docstring("The hand's bodies by id, as penetration_bodies and the manifest name them.", {},
                "a list of str")
          .c_str());
  m.def(
      "camera_count", [](const std::string& spec) { return loadCameras(spec, 256, 256).size(); },
      py::arg("cameras"),
      docstring("The number of fixed cameras a camera spec names (handsynth.Error if it is "
                "bad).",
                {{"cameras", "a preset, \"all\", a comma list or a camera file"}}, "int")
          .c_str());
}

} // namespace hs::python
