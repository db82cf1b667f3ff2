// handsynth: an object in the hand's scene (docs/scenes.md). One rigid primitive per pose (a
// sphere, cylinder, box or capsule of sampled size and orientation) placed against the palm, in
// front of it or beside the hand, at a sampled clearance from the hand's surface, so that it
// touches or nears the hand without passing into it. The views see it (maps, part map with
// objectPartId(), keypoint visibility, sensor depth, previews); the written meshes stay the
// hand's. Everything about pose k's object comes from counters seeded by (seed, k).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hs {

// The kinds of object: none, each primitive, and `mixed` (a primitive drawn per pose, each
// with probability 1/4).
enum class ObjectKind { kNone, kSphere, kCylinder, kBox, kCapsule, kMixed };
const std::vector<std::string>& objectKindNames();   // "none", "sphere", ... (enum order)
ObjectKind parseObjectKind(const std::string& name); // hs::Error naming the value and the names

// Where an object is put, relative to the hand (drawn per pose with probability 1/3 each):
//   palm    against the palm: moved along the palm's normal (palmar side) until its surface is
//           0-2 mm from the hand's (in contact, as when held in the open hand);
//   front   in front of the palm, 10-60 mm from the hand's surface;
//   side    beside the hand (radial or ulnar, 1/2 each), 5-40 mm from it.
enum class ObjectPlacement { kPalm, kFront, kSide };
const std::vector<std::string>& objectPlacementNames(); // "palm", "front", "side"

// Sizes drawn uniformly (mm): sphere radius 20-45; cylinder radius 15-40, half-height 30-90;
// box half-extents 15-60 each; capsule radius 12-30, half-length of its axis 20-70.
struct SceneObject {
  ObjectKind kind = ObjectKind::kNone; // a primitive, or kNone
  ObjectPlacement placement = ObjectPlacement::kPalm;
  double size[3] = {0, 0, 0};   // sphere: r; cylinder, capsule: r, half-length; box: half-extents
  double centre[3] = {0, 0, 0}; // hand space, mm
  double rotation[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}; // object -> hand, row-major; axis: its z
  double clearance_mm = 0; // the drawn distance from the hand's surface (its vertices)
  // A grasp (host/job/grasp.h): the fingers were closed onto the object. Per chain (thumb,
  // index, middle, ring, little): whether it touches (its nearest vertex within kGraspToleranceMm
  // of the object's surface), that vertex (hand space) and its distance to the surface (mm).
  bool grasp = false;
  bool touching[5] = {false, false, false, false, false};
  double contact[5][3] = {};
  double gap_mm[5] = {0, 0, 0, 0, 0};

  // Signed distance (mm) from a hand-space point to the primitive's surface: negative inside.
  // Exact (the closed-form distance of each primitive), 1-Lipschitz.
  double signedDistance(const double p[3]) const;
  // The same object in a mirrored frame (x -> -x: a left hand's own frame).
  SceneObject mirrored() const;
};

// Pose `pose`'s object of `kind` (kNone gives kind kNone), placed against the hand whose
// vertices are `hand` (hand space, 3 floats per vertex, the right hand's frame) with the 21
// keypoints `joints` (MediaPipe order, same frame), from counters seeded by (seed, pose).
// The object's surface ends `clearance_mm` from the nearest hand vertex (to 0.01 mm).
// grasp: placed against the palm (placement palm) at a clearance of 0-1 mm, for the fingers to
// close onto.
SceneObject placeObject(ObjectKind kind, uint64_t seed, size_t pose, const float* hand,
                        size_t vertex_count, const float* joints, bool grasp = false);

// The object's triangle mesh (hand space): positions and outward unit normals (3 floats per
// vertex each), triangles counter-clockwise seen from outside; flat faces have their own
// vertices (a box's edges, a cylinder's rims). The vertex count depends on the kind only.
struct ObjectMesh {
  std::vector<float> positions, normals;
  std::vector<uint32_t> indices;
};
void objectMesh(const SceneObject& object, ObjectMesh& out);

// The part id of object pixels in the part map: one past the background surface's.
uint32_t objectPartId();

} // namespace hs
