#include "host/sinks/array_sink.h"

#include "host/sinks/pose_annotations.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace hs {

namespace {

class ArraySink final : public OutputSink {
public:
  explicit ArraySink(const ArrayTargets& t) : t_(t) {
    if (t_.camera_names) t_.camera_names->assign(t_.count * t_.views, std::string());
  }

  ViewNeed views() const override { return t_.views > 0 ? ViewNeed::kAll : ViewNeed::kNone; }
  bool wantsPenetration() const override { return t_.penetration_mm || t_.penetration_bodies; }

  void writePose(const PoseResult& pose, PoseFiles&) override {
    if (pose.index < t_.first || pose.index - t_.first >= t_.count)
      throw std::logic_error("array sink: pose " + std::to_string(pose.index) + " outside rows");
    const size_t row = pose.index - t_.first;
    const size_t v3 = pose.mesh.vertex_count * 3;
    if (t_.vertices) std::memcpy(t_.vertices + row * v3, pose.mesh.positions, v3 * sizeof(float));
    if (t_.normals) std::memcpy(t_.normals + row * v3, pose.mesh.normals, v3 * sizeof(float));
    if (t_.left) t_.left[row] = pose.left ? 1 : 0;
    if (wantsPenetration() && !pose.penetration)
      throw std::logic_error("array sink: the pipeline measured no penetration");
    if (t_.penetration_mm) t_.penetration_mm[row] = pose.penetration->depth_mm;
    if (t_.penetration_bodies) {
      t_.penetration_bodies[row * 2] = int8_t(pose.penetration->inner);
      t_.penetration_bodies[row * 2 + 1] = int8_t(pose.penetration->outer);
    }
    const bool annotate = t_.keypoints_hand || t_.keypoints_camera || t_.keypoints_2d || t_.visible;
    if (t_.hands == 2 && !pose.second)
      throw std::logic_error("array sink: the pose has no second hand");
    const PoseKeypoints keypoints = annotate ? poseKeypoints(pose) : PoseKeypoints{};
    const PoseKeypoints second =
        annotate && pose.second ? secondHandKeypoints(*pose.second) : PoseKeypoints{};
    const PoseKeypoints* hands[2] = {&keypoints, &second};
    constexpr size_t H = HS_NUM_JOINTS;
    const size_t J = H * size_t(t_.hands);
    if (t_.keypoints_hand)
      for (size_t j = 0; j < J; ++j)
        std::memcpy(t_.keypoints_hand + (row * J + j) * 3,
                    hands[j / H]->hand + size_t(t_.order[j % H]) * 3, 3 * sizeof(float));
    if (pose.second) {
      if (t_.second_dofs)
        std::memcpy(t_.second_dofs + row * size_t(kNumDofs), pose.second->dofs_file,
                    size_t(kNumDofs) * sizeof(float));
      if (t_.second_arrangement) t_.second_arrangement[row] = int8_t(pose.second->arrangement_id);
    }
    if (pose.object) {
      const SceneObject& o = *pose.object;
      if (t_.object_kind) t_.object_kind[row] = int8_t(o.kind);
      if (t_.object_placement) t_.object_placement[row] = int8_t(o.placement);
      if (t_.object_size) std::memcpy(t_.object_size + row * 3, o.size, sizeof o.size);
      if (t_.object_centre) std::memcpy(t_.object_centre + row * 3, o.centre, sizeof o.centre);
      if (t_.object_rotation)
        std::memcpy(t_.object_rotation + row * 9, o.rotation, sizeof o.rotation);
      if (t_.object_clearance) t_.object_clearance[row] = o.clearance_mm;
      for (size_t c = 0; c < 5; ++c) {
        if (t_.object_contacts)
          for (size_t x = 0; x < 3; ++x)
            t_.object_contacts[(row * 5 + c) * 3 + x] = o.contact[c][x];
        if (t_.object_gaps) t_.object_gaps[row * 5 + c] = o.gap_mm[c];
        if (t_.object_touching) t_.object_touching[row * 5 + c] = o.touching[c] ? 1 : 0;
      }
      if (t_.grasp_dofs)
        std::memcpy(t_.grasp_dofs + row * size_t(kNumDofs), pose.dofs_file,
                    size_t(kNumDofs) * sizeof(float));
    }
    if (t_.views == 0) return;
    if (pose.views.size() != t_.views)
      throw std::logic_error("array sink: pose has " + std::to_string(pose.views.size()) +
                             " views, expected " + std::to_string(t_.views));
    const size_t pixels = size_t(t_.width) * size_t(t_.height);
    for (size_t v = 0; v < t_.views; ++v) {
      const size_t rv = row * t_.views + v;
      const Camera& cam = *pose.views[v].camera;
      const RasterMaps& maps = *pose.views[v].maps;
      if (maps.width != t_.width || maps.height != t_.height)
        throw std::logic_error("array sink: view size differs from the targets'");
      if (t_.depth) std::memcpy(t_.depth + rv * pixels, maps.depth.data(), pixels * 4);
      if (t_.depth_sensor && pose.views[v].sensor)
        std::memcpy(t_.depth_sensor + rv * pixels, pose.views[v].sensor->data(), pixels * 4);
      if (t_.normal_maps)
        std::memcpy(t_.normal_maps + rv * pixels * 3, maps.normal.data(), pixels * 12);
      if (t_.part) {
        uint8_t* out = t_.part + rv * pixels;
        for (size_t p = 0; p < pixels; ++p) out[p] = uint8_t(maps.part[p]);
      }
      if (t_.part_amodal && pose.views[v].amodal_part) {
        uint8_t* out = t_.part_amodal + rv * pixels;
        const std::vector<uint32_t>& amodal = *pose.views[v].amodal_part;
        for (size_t p = 0; p < pixels; ++p) out[p] = uint8_t(amodal[p]);
      }
      if (t_.camera_names) (*t_.camera_names)[rv] = cam.name;
      if (t_.intrinsics) {
        const double k[9] = {cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1};
        std::memcpy(t_.intrinsics + rv * 9, k, sizeof k);
      }
      if (t_.extrinsics)
        std::memcpy(t_.extrinsics + rv * 16, cam.camera_from_hand.data(), 16 * sizeof(double));
      if (t_.bbox) {
        std::array<int, 4> box = {-1, -1, -1, -1};
        handBox(maps, box);
        for (int c = 0; c < 4; ++c) t_.bbox[rv * 4 + size_t(c)] = box[size_t(c)];
      }
      if (t_.bbox_left && pose.second) {
        std::array<int, 4> box = {-1, -1, -1, -1};
        handBox(maps, box, kSecondHandPartOffset);
        for (int c = 0; c < 4; ++c) t_.bbox_left[rv * 4 + size_t(c)] = box[size_t(c)];
      }
      if (!(t_.keypoints_camera || t_.keypoints_2d || t_.visible)) continue;
      ViewKeypoints views[2];
      views[0] = viewKeypoints(keypoints, pose, v);
      if (pose.second) views[1] = viewKeypoints(second, *pose.second->rig, pose.views[v]);
      for (size_t j = 0; j < J; ++j) {
        const ViewKeypoints& k = views[j / H];
        const size_t src = size_t(t_.order[j % H]);
        if (t_.keypoints_camera)
          for (size_t c = 0; c < 3; ++c)
            t_.keypoints_camera[(rv * J + j) * 3 + c] = k.camera[src][c];
        if (t_.keypoints_2d)
          for (size_t c = 0; c < 2; ++c)
            t_.keypoints_2d[(rv * J + j) * 2 + c] =
                k.in_front[src] ? k.pixel[src][c] : std::numeric_limits<double>::quiet_NaN();
        if (t_.visible) t_.visible[rv * J + j] = k.visible[src] ? 1 : 0;
      }
    }
  }

private:
  ArrayTargets t_;
};

} // namespace

std::unique_ptr<OutputSink> makeArraySink(const ArrayTargets& targets) {
  return std::make_unique<ArraySink>(targets);
}

} // namespace hs
