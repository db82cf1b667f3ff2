#include "host/job/pipeline.h"

#include "host/eval/posed_mesh.h"
#include "host/job/grasp.h"
#include "host/job/interrupt.h"
#include "host/poses/random_poses.h"
#include "host/render/penetration.h"
#include "host/render/raster.h"
#include "host/util/error.h"
#include "host/util/file_util.h"

#include <tbb/concurrent_queue.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace hs {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Chunks in flight: read, evaluate and write overlap.
constexpr size_t kChunksInFlight = 3;

struct Chunk {
  size_t first = 0; // global index of the first pose
  PoseBatch poses;
  std::vector<HsRig> rigs;          // per pose when the poses carry shapes, else empty
  std::vector<SceneObject> objects; // per pose when grasping (the right hand's frame), else empty
  std::vector<SecondHand> second;   // per pose with a second hand, else empty
  std::vector<float> second_dofs;   // their DOFs, kNumDofs per pose
  PosedBatch posed2;                // their meshes (mirrored: left hands)
  PosedBatch posed;
  std::vector<PoseFiles> files; // per pose, filled by the sinks
  std::vector<unsigned long long> bytes;
  std::vector<size_t> file_counts;
};

// A scene's mesh with an object appended (its vertices after the scene's, part objectPartId()).
struct SceneBuffers {
  std::vector<float> positions, normals;
  std::vector<uint32_t> indices;
  std::vector<uint8_t> part_ids;
  std::vector<uint8_t> object_parts; // withObject's
};

// Two scenes as one (b's vertices after a's).
SensorScene joinScenes(const SensorScene& a, const SensorScene& b, SceneBuffers& out) {
  const size_t n = a.vertex_count;
  out.positions.assign(a.positions, a.positions + 3 * n);
  out.positions.insert(out.positions.end(), b.positions, b.positions + 3 * b.vertex_count);
  out.normals.assign(a.normals, a.normals + 3 * n);
  out.normals.insert(out.normals.end(), b.normals, b.normals + 3 * b.vertex_count);
  out.indices.assign(a.indices, a.indices + 3 * a.triangle_count);
  for (size_t i = 0; i < 3 * b.triangle_count; ++i)
    out.indices.push_back(uint32_t(n) + b.indices[i]);
  out.part_ids.assign(a.part_ids, a.part_ids + n);
  out.part_ids.insert(out.part_ids.end(), b.part_ids, b.part_ids + b.vertex_count);
  return {out.positions.data(), out.normals.data(),     out.positions.size() / 3,
          out.indices.data(),   out.indices.size() / 3, out.part_ids.data()};
}

SensorScene withObject(const SensorScene& base, const ObjectMesh& object, SceneBuffers& out) {
  std::vector<uint8_t>& parts = out.object_parts;
  parts.assign(object.positions.size() / 3, uint8_t(objectPartId()));
  const SensorScene o{object.positions.data(),     object.normals.data(),
                      object.positions.size() / 3, object.indices.data(),
                      object.indices.size() / 3,   parts.data()};
  return joinScenes(base, o, out);
}

// Per-thread rasterization state, reused across poses (nothing allocated once warm).
struct ViewScratch {
  std::vector<Camera> cameras;
  std::vector<RasterMaps> maps;
  RasterScratch raster;
  std::vector<float> right_positions, right_normals; // a left pose's right hand
  SensorScratch sensor;
  std::vector<std::vector<float>> sensor_depth; // per view
  std::vector<BackgroundPlane> backgrounds;     // per view
  // The scene with the long arm (host/render/arm.h): the views' (a right hand's frame) and, for
  // a left hand, its own frame's (the sensor's second viewpoint).
  std::vector<float> arm_positions, arm_normals, arm_own_positions, arm_own_normals;
  // With an object: its mesh in the views' frame and in the hand's own frame, the scenes with
  // it, the hand's mesh at the placement's tessellation, and the hand alone per view (amodal).
  ObjectMesh object_mesh, object_own_mesh;
  SceneBuffers scene, own_scene, two_hands;
  std::vector<float> second_arm_positions, second_arm_normals; // the second hand's long arm
  std::vector<RasterMaps> amodal;
  std::vector<float> background_points; // the hand's and the object's vertices, own frame
};

// x -> -x of n values `stride` floats apart, in place.
void negateEvery(float* v, size_t n, size_t stride) {
  for (size_t i = 0; i < n; ++i) v[i * stride] = -v[i * stride];
}

// Pose i of an evaluated chunk as a left hand: the right hand mirrored in x (docs/hand-model.md
// "Left hands"): vertices, normals, joints and control points, in place (the batched .npy arrays
// then hold the left hand too).
void mirrorPose(PosedBatch& posed, size_t i, const Topology& topo) {
  negateEvery(posed.positions.data() + i * topo.vertex_count * 3, topo.vertex_count, 3);
  negateEvery(posed.normals.data() + i * topo.vertex_count * 3, topo.vertex_count, 3);
  negateEvery(posed.joints.data() + i * kJointFloatsPerPose, size_t(HS_NUM_JOINTS), 3);
  negateEvery(posed.ctrl.data() + i * kCtrlFloatsPerPose, kCtrlFloatsPerPose / 4, 4);
}

// A view of the right hand -> the same view of its mirror image, the left hand seen by the
// mirrored camera (hs::mirroredCamera): columns reversed, normals' camera x negated (0 - x keeps
// the background's +0).
void mirrorMaps(RasterMaps& m) {
  const size_t w = size_t(m.width);
  for (size_t y = 0; y < size_t(m.height); ++y) {
    float* depth = m.depth.data() + y * w;
    uint32_t* part = m.part.data() + y * w;
    float* normal = m.normal.data() + y * w * 3;
    std::reverse(depth, depth + w);
    std::reverse(part, part + w);
    for (size_t a = 0, b = w - 1; a < b; ++a, --b)
      std::swap_ranges(normal + a * 3, normal + a * 3 + 3, normal + b * 3);
    for (size_t x = 0; x < w; ++x) normal[x * 3] = 0.0f - normal[x * 3];
  }
}

} // namespace

std::shared_ptr<const HandPenetrationModel> handPenetrationModel(const HandProfile& profile) {
  auto out = std::make_shared<HandPenetrationModel>();
  out->topo = buildSharedTopology(kPenetrationTess, profile.rig);
  const PosedBatch rest = posedMesh(profile, *out->topo, profile.rest.data());
  out->model = makePenetrationModel(*out->topo, rest.positions.data());
  return out;
}

Penetration measureHandPenetration(const HandPenetrationModel& model, const HsRig& rig,
                                   const float* pose_file_units, const Topology& run_topo,
                                   const float* right_positions) {
  if (run_topo.tess == model.topo->tess) return measurePenetration(model.model, right_positions);
  const PosedBatch again = posedMesh(rig, *model.topo, pose_file_units);
  return measurePenetration(model.model, again.positions.data());
}

PipelineStats runPipeline(PipelineInput& in) {
  PipelineStats stats;
  const Topology& topo = in.evaluator->topology();
  const size_t chunk_size = std::max<size_t>(1, in.chunk);
  ViewNeed need = ViewNeed::kNone;
  for (OutputSink* sink : in.sinks) need = std::max(need, sink->views());
  if (need != ViewNeed::kNone && !in.cameras)
    throw std::logic_error("pipeline: a sink needs views but there is no camera provider");
  // Penetration, when a sink wants it: every pose measured once for all sinks.
  std::shared_ptr<const HandPenetrationModel> penetration;
  for (OutputSink* sink : in.sinks)
    if (sink->wantsPenetration() && !penetration)
      penetration = in.penetration ? in.penetration : handPenetrationModel(*in.profile);
  // An object is placed against the hand's mesh at kPenetrationTess (the penetration model's).
  std::shared_ptr<const HandPenetrationModel> object_model;
  if (in.object != ObjectKind::kNone)
    object_model = penetration      ? penetration
                   : in.penetration ? in.penetration
                                    : handPenetrationModel(*in.profile);
  // A second hand's part ids (its own + kSecondHandPartOffset), on the mesh and on the long arm.
  std::vector<uint8_t> second_parts, second_arm_parts;
  if (in.second_hands) {
    for (uint8_t p : topo.part_ids) second_parts.push_back(uint8_t(p + kSecondHandPartOffset));
    if (in.arm)
      for (uint8_t p : in.arm->part_ids)
        second_arm_parts.push_back(uint8_t(p + kSecondHandPartOffset));
  }
  std::unique_ptr<const GraspModel> grasp_model;
  if (in.grasp && object_model)
    grasp_model =
        std::make_unique<const GraspModel>(makeGraspModel(*in.profile, object_model->topo));

  std::vector<std::unique_ptr<Chunk>> pool;
  tbb::concurrent_bounded_queue<Chunk*> free_chunks;
  for (size_t t = 0; t < kChunksInFlight; ++t) {
    pool.push_back(std::make_unique<Chunk>());
    free_chunks.push(pool.back().get());
  }
  Chunk* first_chunk = nullptr;
  free_chunks.pop(first_chunk);
  std::swap(first_chunk->poses, in.first_chunk);
  first_chunk->first = in.source->nextIndex() - first_chunk->poses.count;

  tbb::enumerable_thread_specific<ViewScratch> view_scratch;
  std::atomic<long long> write_ns{0};
  bool input_done = false;

  // Every output of one pose: rasterize the views a sink wants, then each sink in order.
  auto writePose = [&](Chunk& ch, size_t i) {
    PoseResult pose;
    pose.index = ch.first + i;
    pose.name = poseStem(pose.index);
    pose.id = ch.poses.ids[i].empty() ? pose.name : ch.poses.ids[i];
    pose.dofs_file = ch.poses.pose(i);
    pose.rig = ch.rigs.empty() ? &in.profile->rig : &ch.rigs[i];
    pose.shape = ch.poses.shape(i);
    pose.time_s = ch.poses.times.empty() ? -1.0 : ch.poses.times[i];
    pose.source_fields = ch.poses.record_fields.empty() ? nullptr : &ch.poses.record_fields[i];
    pose.dofs_kernel = ch.posed.dofsOf(i);
    pose.ctrl = ch.posed.ctrlOf(i);
    pose.joints = ch.posed.jointsOf(i);
    pose.mesh = ch.posed.mesh(i, topo);
    pose.left = isLeftHand(in.hand, in.side_seed, pose.index);
    // Mirrored in place after evaluation; its triangles wound the other way to face out again.
    if (pose.left) pose.mesh.indices = topo.indices_mirrored.data();
    // A left hand's views and penetration are its right hand's (docs/hand-model.md "Left
    // hands"): the mirrored mesh mirrored back, with the right hand's winding.
    ViewScratch& vs = view_scratch.local();
    const float* right_positions = pose.mesh.positions;
    if (pose.left && (need != ViewNeed::kNone || penetration || object_model)) {
      const size_t floats = pose.mesh.vertex_count * 3;
      vs.right_positions.assign(pose.mesh.positions, pose.mesh.positions + floats);
      negateEvery(vs.right_positions.data(), pose.mesh.vertex_count, 3);
      right_positions = vs.right_positions.data();
    }
    // The second hand: a left hand in the first's (a right hand's) frame.
    SecondHandView second_view;
    if (!ch.second.empty()) {
      const SecondHand& s = ch.second[i];
      second_view.dofs_file = s.dofs;
      second_view.dofs_kernel = ch.posed2.dofsOf(i);
      second_view.rig = &in.profile->rig;
      second_view.mesh = ch.posed2.mesh(i, topo);
      second_view.mesh.indices = topo.indices_mirrored.data();
      second_view.arrangement = handArrangementNames()[size_t(s.arrangement)].c_str();
      second_view.arrangement_id = int(s.arrangement);
      second_view.attempts = s.attempts;
      second_view.penetration_mm = s.penetration_mm;
      second_view.unresolved = s.unresolved;
      pose.second = &second_view;
    }
    Penetration depth;
    if (penetration) {
      // With a second hand: both hands' parts in each other and in themselves.
      depth = pose.second
                  ? in.second_hands->measure(pose.dofs_file, *pose.rig, pose.second->dofs_file)
                  : measureHandPenetration(*penetration, *pose.rig, pose.dofs_file, topo,
                                           right_positions);
      pose.penetration = &depth;
    }
    // The object, placed in the right hand's frame against its mesh and keypoints at the model's
    // tessellation, evaluated again on the serial evaluator (the same bits for any --tess and back
    // end); the sinks get it in the hand's own frame.
    SceneObject object, own_object;
    if (!ch.objects.empty()) {
      object = ch.objects[i];
      own_object = pose.left ? object.mirrored() : object;
      pose.object = &own_object;
    } else if (object_model) {
      PosedBatch hand16 = posedMesh(*pose.rig, *object_model->topo, pose.dofs_file);
      size_t vertices = object_model->topo->vertex_count;
      if (pose.second) {
        // Against both hands: the second's mesh (mirrored) after the first's.
        const PosedBatch second =
            posedMesh(*pose.second->rig, *object_model->topo, pose.second->dofs_file);
        const size_t at = hand16.positions.size();
        hand16.positions.insert(hand16.positions.end(), second.positions.begin(),
                                second.positions.end());
        for (size_t k = at; k < hand16.positions.size(); k += 3)
          hand16.positions[k] = -hand16.positions[k];
        vertices *= 2;
      }
      object = placeObject(in.object, in.object_seed, pose.index, hand16.positions.data(), vertices,
                           hand16.jointsOf(0));
      own_object = pose.left ? object.mirrored() : object;
      pose.object = &own_object;
    }
    if (need != ViewNeed::kNone) {
      in.cameras->camerasFor(pose.index, pose.dofs_file, *pose.rig, vs.cameras);
      if (vs.cameras.size() != in.cameras->viewsPerPose() || vs.cameras.empty())
        throw std::logic_error("camera provider: pose " + std::to_string(pose.index) + " has " +
                               std::to_string(vs.cameras.size()) + " views, expected " +
                               std::to_string(in.cameras->viewsPerPose()) + " (>= 1)");
      const size_t n =
          need == ViewNeed::kAll ? vs.cameras.size() : std::min<size_t>(1, vs.cameras.size());
      if (vs.maps.size() < n) vs.maps.resize(n);
      // A left hand's views are its right hand's, mirrored (docs/hand-model.md "Left hands"):
      // rasterizing the mirrored mesh directly would differ at pixel centres on edges (the top-left
      // fill rule mirrored is another rule) and in the rounding of u = W - (fx x / z + cx).
      const float* positions = right_positions;
      const float* normals = pose.mesh.normals;
      const uint32_t* indices = pose.mesh.indices;
      if (pose.left) {
        const size_t floats = pose.mesh.vertex_count * 3;
        vs.right_normals.assign(normals, normals + floats);
        negateEvery(vs.right_normals.data(), pose.mesh.vertex_count, 3);
        normals = vs.right_normals.data();
        indices = topo.indices.data();
      }
      // The scene the views see: the hand, or the hand with the long arm in place of its dome.
      SensorScene scene{
          positions,         normals, pose.mesh.vertex_count, indices, pose.mesh.triangle_count,
          pose.mesh.part_ids};
      if (in.arm) {
        armScene(*in.arm, positions, normals, vs.arm_positions, vs.arm_normals);
        scene = {vs.arm_positions.data(), vs.arm_normals.data(),   in.arm->vertexCount(),
                 in.arm->indices.data(),  in.arm->triangleCount(), in.arm->part_ids.data()};
      }
      // With a second hand: both hands (the second's long arm too).
      if (pose.second) {
        const MeshView& m2 = pose.second->mesh;
        SensorScene second{m2.positions, m2.normals,        m2.vertex_count,
                           m2.indices,   m2.triangle_count, second_parts.data()};
        if (in.arm) {
          armScene(*in.arm, m2.positions, m2.normals, vs.second_arm_positions,
                   vs.second_arm_normals);
          second = {vs.second_arm_positions.data(), vs.second_arm_normals.data(),
                    in.arm->vertexCount(),          in.arm->indices_mirrored.data(),
                    in.arm->triangleCount(),        second_arm_parts.data()};
        }
        scene = joinScenes(scene, second, vs.two_hands);
      }
      // With an object: the scene with it, and the hand alone for the amodal part map.
      const SensorScene hand_scene = scene;
      if (pose.object) {
        objectMesh(object, vs.object_mesh);
        scene = withObject(scene, vs.object_mesh, vs.scene);
        if (vs.amodal.size() < n) vs.amodal.resize(n);
      }
      for (size_t v = 0; v < n; ++v) {
        rasterize(vs.maps[v], vs.raster, vs.cameras[v], scene.positions, scene.normals,
                  scene.vertex_count, scene.indices, scene.triangle_count, scene.part_ids);
        if (pose.left) mirrorMaps(vs.maps[v]);
        if (pose.object) {
          rasterize(vs.amodal[v], vs.raster, vs.cameras[v], hand_scene.positions,
                    hand_scene.normals, hand_scene.vertex_count, hand_scene.indices,
                    hand_scene.triangle_count, hand_scene.part_ids);
          if (pose.left) mirrorMaps(vs.amodal[v]);
        }
      }
      if (pose.left)
        for (Camera& cam : vs.cameras) cam = mirroredCamera(cam);
      // The background behind or under the final view's hand (a left hand's own mesh and
      // mirrored camera), then the sensor, which sees both (its second viewpoint rasterizes the
      // left hand's own mesh).
      const bool background = in.background.kind != BackgroundKind::kNone;
      const bool sensor = in.sensor != nullptr;
      // The scene in the hand's own frame (a left hand's own mesh, as its cameras are now
      // mirrored), for the sensor's second viewpoint and the background's placement (against
      // the hand and its object).
      SensorScene own{pose.mesh.positions, pose.mesh.normals,        pose.mesh.vertex_count,
                      pose.mesh.indices,   pose.mesh.triangle_count, pose.mesh.part_ids};
      if (pose.second) {
        own = scene; // the first hand is a right hand: the scene is in its own frame
      } else if (sensor || (background && pose.object)) {
        if (in.arm && !pose.left) {
          own = hand_scene;
        } else if (in.arm) {
          armScene(*in.arm, pose.mesh.positions, pose.mesh.normals, vs.arm_own_positions,
                   vs.arm_own_normals);
          own = {vs.arm_own_positions.data(), vs.arm_own_normals.data(),
                 in.arm->vertexCount(),       in.arm->indices_mirrored.data(),
                 in.arm->triangleCount(),     in.arm->part_ids.data()};
        }
        if (pose.object && !pose.left) {
          own = scene;
        } else if (pose.object) {
          objectMesh(own_object, vs.object_own_mesh);
          own = withObject(own, vs.object_own_mesh, vs.own_scene);
        }
      }
      if (background) {
        vs.backgrounds.resize(n);
        // Placed against the hand's own mesh (and its object's, when it has one; the long arm's
        // extension is not counted, as without an object).
        const float* against = pose.mesh.positions;
        size_t against_count = pose.mesh.vertex_count;
        if (pose.second) { // both hands' meshes (the first is a right hand: its own frame)
          vs.background_points.assign(pose.mesh.positions,
                                      pose.mesh.positions + 3 * pose.mesh.vertex_count);
          vs.background_points.insert(vs.background_points.end(), pose.second->mesh.positions,
                                      pose.second->mesh.positions +
                                          3 * pose.second->mesh.vertex_count);
          against = vs.background_points.data();
          against_count = vs.background_points.size() / 3;
        }
        if (pose.object) {
          const ObjectMesh& own_mesh = pose.left ? vs.object_own_mesh : vs.object_mesh;
          vs.background_points.assign(pose.mesh.positions,
                                      pose.mesh.positions + 3 * pose.mesh.vertex_count);
          vs.background_points.insert(vs.background_points.end(), own_mesh.positions.begin(),
                                      own_mesh.positions.end());
          against = vs.background_points.data();
          against_count = vs.background_points.size() / 3;
        }
        for (size_t v = 0; v < n; ++v) {
          vs.backgrounds[v] = placeBackground(in.background, in.background_seed, pose.index, v,
                                              vs.cameras[v], against, against_count);
          drawBackground(vs.backgrounds[v], vs.cameras[v], vs.maps[v]);
        }
      }
      if (sensor) {
        if (vs.sensor_depth.size() < n) vs.sensor_depth.resize(n);
        for (size_t v = 0; v < n; ++v)
          applySensor(*in.sensor, in.sensor_seed, pose.index, v, vs.cameras[v], vs.maps[v], own,
                      vs.sensor, vs.sensor_depth[v]);
      }
      for (size_t v = 0; v < n; ++v)
        pose.views.push_back({&vs.cameras[v], &vs.maps[v], sensor ? &vs.sensor_depth[v] : nullptr,
                              background && vs.backgrounds[v].kind != BackgroundKind::kNone
                                  ? &vs.backgrounds[v]
                                  : nullptr,
                              pose.object ? &vs.amodal[v].part : nullptr});
    }
    PoseFiles& files = ch.files[i];
    files = PoseFiles();
    for (OutputSink* sink : in.sinks) sink->writePose(pose, files);
    // The run's summary: every per-pose file once (batch files count themselves at the end).
    unsigned long long bytes = 0;
    size_t count = 0;
    const std::string dir = in.out_dir + "/";
    for (const PoseFiles::File& f : files.files)
      if (f.per_pose) bytes += fileSizeOrZero(dir + f.path), ++count;
    for (const std::string& f : files.view_files)
      if (!f.empty()) bytes += fileSizeOrZero(dir + f), ++count;
    for (const auto& view : files.view_extra)
      for (const auto& kf : view) bytes += fileSizeOrZero(dir + kf.second), ++count;
    ch.bytes[i] = bytes;
    ch.file_counts[i] = count;
  };

  tbb::parallel_pipeline(
      kChunksInFlight,
      tbb::make_filter<
          void, Chunk*>(tbb::filter_mode::serial_in_order, [&](tbb::flow_control& fc) -> Chunk* {
        if (input_done || (in.stop_on_signal && interruptSignal())) {
          // A signal: no more reading; the chunks in flight finish and are listed.
          if (!input_done) stats.interrupted = interruptSignal();
          input_done = true;
          if (first_chunk) free_chunks.push(first_chunk), first_chunk = nullptr;
          fc.stop();
          return nullptr;
        }
        Clock::time_point t0 = Clock::now();
        Chunk* ch = first_chunk;
        first_chunk = nullptr;
        if (!ch) {
          free_chunks.pop(ch);
          ch->first = in.source->nextIndex();
          try {
            in.source->next(ch->poses, chunk_size);
          } catch (const Error& e) {
            // Stop reading; every complete chunk before this one still goes through.
            stats.input_error = e.what();
            ch->poses.count = 0;
          }
        }
        stats.read_s += secondsSince(t0);
        if (ch->poses.count == 0) {
          input_done = true;
          free_chunks.push(ch);
          fc.stop();
          return nullptr;
        }
        return ch;
      }) & tbb::make_filter<Chunk*, Chunk*>(tbb::filter_mode::serial_in_order, [&](Chunk* ch) {
        Clock::time_point t0 = Clock::now();
        const size_t n = ch->poses.count;
        ch->rigs.clear();
        if (!ch->poses.shapes.empty()) {
          // A shaped hand per pose (host/model/shape.h): the rig rebuilt, palm sheet included.
          ch->rigs.resize(n);
          tbb::parallel_for(size_t(0), n, [&](size_t i) {
            ch->rigs[i] = shapedRig(*in.profile, ch->poses.shape(i));
          });
        }
        ch->objects.clear();
        if (grasp_model) {
          // Each pose's fingers closed onto its object (the pose changed in place).
          ch->objects.resize(n);
          tbb::parallel_for(size_t(0), n, [&](size_t i) {
            ch->objects[i] = graspObject(in.object, in.object_seed, ch->first + i, *in.profile,
                                         ch->rigs.empty() ? in.profile->rig : ch->rigs[i],
                                         *grasp_model, ch->poses.pose(i));
          });
        }
        const RigSpan rigs =
            ch->rigs.empty() ? RigSpan(in.profile->rig) : RigSpan(ch->rigs.data(), 1);
        evaluatePoses(ch->posed, *in.evaluator, rigs, ch->poses.values.data(), n);
        ch->second.clear();
        if (in.second_hands) {
          // Each pose's second hand, placed against it, evaluated and mirrored (a left hand).
          ch->second.resize(n);
          tbb::parallel_for(size_t(0), n, [&](size_t i) {
            // The pose file's second hand, or one drawn for the pose.
            const HsRig& rig = ch->rigs.empty() ? in.profile->rig : ch->rigs[i];
            ch->second[i] =
                ch->poses.second.empty()
                    ? in.second_hands->draw(ch->first + i, ch->poses.pose(i), rig)
                    : in.second_hands->given(ch->poses.secondPose(i), ch->poses.pose(i), rig);
          });
          ch->second_dofs.resize(n * size_t(kNumDofs));
          for (size_t i = 0; i < n; ++i)
            std::copy(ch->second[i].dofs, ch->second[i].dofs + kNumDofs,
                      ch->second_dofs.begin() + std::ptrdiff_t(i * size_t(kNumDofs)));
          evaluatePoses(ch->posed2, *in.evaluator, RigSpan(in.profile->rig), ch->second_dofs.data(),
                        n);
          for (size_t i = 0; i < n; ++i) mirrorPose(ch->posed2, i, topo);
        }
        for (size_t i = 0; i < ch->poses.count; ++i)
          if (isLeftHand(in.hand, in.side_seed, ch->first + i)) mirrorPose(ch->posed, i, topo);
        stats.compute_s += secondsSince(t0);
        return ch;
      }) & tbb::make_filter<Chunk*, Chunk*>(tbb::filter_mode::parallel, [&](Chunk* ch) {
        Clock::time_point t0 = Clock::now();
        const size_t n = ch->poses.count;
        ch->files.resize(n);
        ch->bytes.assign(n, 0);
        ch->file_counts.assign(n, 0);
        // Isolated: a thread waiting inside one pose's work must not pick up another pose (it
        // would reuse this thread's view scratch while the first pose still holds it).
        tbb::parallel_for(size_t(0), n, [&](size_t i) {
          tbb::this_task_arena::isolate([&] { writePose(*ch, i); });
        });
        write_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
        return ch;
      }) & tbb::make_filter<Chunk*, void>(tbb::filter_mode::serial_in_order, [&](Chunk* ch) {
        Clock::time_point t0 = Clock::now();
        const size_t n = ch->poses.count;
        const ChunkResult result{ch->first, n, ch->posed.positions.data(),
                                 ch->posed.normals.data()};
        for (OutputSink* sink : in.sinks) sink->appendChunk(result, ch->files);
        for (size_t i = 0; i < n; ++i) {
          stats.bytes += ch->bytes[i];
          stats.files += ch->file_counts[i];
        }
        stats.poses += n;
        free_chunks.push(ch);
        stats.record_s += secondsSince(t0);
        if (in.progress) in.progress->update(stats.poses, false);
      }));
  stats.write_s = double(write_ns.load()) * 1e-9;
  return stats;
}

} // namespace hs
