// handsynth: the in-memory output: a sink that fills a front end's arrays (the Python module's
// numpy arrays) instead of writing files, with the same numbers the file sinks write (the
// annotations come from host/sinks/pose_annotations.h, as the manifest's do).
#pragma once

#include "host/render/keypoints.h"
#include "host/sinks/output_sink.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hs {

// Where pose (first + i) of a run goes: row i of every array; a null pointer is not filled.
// Arrays are row-major; K = views per pose, V = vertices, J = 21 keypoints (in `order`).
struct ArrayTargets {
  size_t first = 0, count = 0; // global index of row 0; rows
  size_t views = 0;            // K
  int width = 0, height = 0;   // of every view
  JointOrder order{};          // the keypoints' order (jointOrder(name))
  int hands = 1; // 2: every pose has a second hand: J = 42 (the first's 21, then the second's)
  float* vertices = nullptr;       // count x V x 3, mm (a left hand mirrored, as in the mesh files)
  float* normals = nullptr;        // count x V x 3
  uint8_t* left = nullptr;         // count: 1 for a left hand
  float* keypoints_hand = nullptr; // count x J x 3, mm (the manifest's keypoints_hand)
  // The manifest's penetration (host/render/penetration.h) unrounded: the depth in mm (0: none)
  // and its bodies (inner, outer; -1 -1 when none), ids as in penetrationBodyName.
  double* penetration_mm = nullptr;     // count
  int8_t* penetration_bodies = nullptr; // count x 2
  // Views (only when views > 0):
  float* depth = nullptr;             // count x K x H x W, mm, +infinity background (EXR Z)
  float* depth_sensor = nullptr;      // count x K x H x W, mm, 0 invalid (EXR Z.sensor; filled
                                      // when the run has a sensor model)
  float* normal_maps = nullptr;       // count x K x H x W x 3, camera space (EXR N.X N.Y N.Z)
  uint8_t* part = nullptr;            // count x K x H x W, part ids (EXR part), 0 background
  uint8_t* part_amodal = nullptr;     // count x K x H x W, the hand alone (EXR part.amodal;
                                      // filled when the run has an object)
  double* keypoints_camera = nullptr; // count x K x J x 3, mm
  double* keypoints_2d = nullptr;     // count x K x J x 2, pixels; NaN when not in front
  uint8_t* visible = nullptr;         // count x K x J
  double* intrinsics = nullptr;       // count x K x 3 x 3: [[fx 0 cx] [0 fy cy] [0 0 1]]
  double* extrinsics = nullptr;       // count x K x 4 x 4: camera_from_hand
  int32_t* bbox = nullptr;            // count x K x 4: x0 y0 x1 y1, or -1 x 4 (not in view)
  std::vector<std::string>* camera_names = nullptr; // count x K names, filled when not null
  // The pose's object (host/render/scene_object.h; filled when the run has one), as the
  // manifest's: kind and placement (objectKindNames(), objectPlacementNames() indices), size (3,
  // unused 0), centre (3), rotation (3 x 3, object -> hand), clearance.
  int8_t* object_kind = nullptr;      // count
  int8_t* object_placement = nullptr; // count
  double* object_size = nullptr;      // count x 3
  double* object_centre = nullptr;    // count x 3
  double* object_rotation = nullptr;  // count x 9
  double* object_clearance = nullptr; // count
  // A grasp's (SceneObject::grasp): per chain, thumb .. little, the contact point (hand space),
  // its gap (mm) and whether it touches; and the closed pose (file units).
  double* object_contacts = nullptr;  // count x 5 x 3
  double* object_gaps = nullptr;      // count x 5
  uint8_t* object_touching = nullptr; // count x 5
  float* grasp_dofs = nullptr;        // count x kNumDofs
  // A second hand's (hands = 2): its DOFs (file units, its right-hand mirror image's), its
  // arrangement (handArrangementNames() index, host/job/two_hands.h) and box per view.
  float* second_dofs = nullptr;         // count x kNumDofs
  int8_t* second_arrangement = nullptr; // count
  int32_t* bbox_left = nullptr;         // count x K x 4, as bbox
};

// The sink (ViewNeed::kAll when targets.views > 0). Writes only into `targets` (which must
// outlive it); rows outside [first, first + count) are a logic error.
std::unique_ptr<OutputSink> makeArraySink(const ArrayTargets& targets);

} // namespace hs
