// handsynth: the arm in the views. The profile's forearm (docs/hand-model.md "Forearm") ends in
// a dome a little past the frame of the presets; a camera that sees a whole arm (head-mounted,
// across the room) would see that dome as the arm's end. With the long arm, every view draws
// the forearm continued past its end: its end ring (where the surface runs along the forearm's
// axis, G1 with it) extruded straight along that axis for kArmLengthMm and closed there, in
// place of the end dome; part id of the forearm. The axis (+z of the forearm's rest frame,
// turned by the pose's global rotation) is found on each mesh: perpendicular to the ring's
// normals, which are perpendicular to it. Only the views (maps, sensor depth, previews, keypoint
// visibility) see it; the written meshes keep the profile's forearm and dome, and the hand's
// boxes and framing ignore the forearm as before.
#pragma once

#include "host/model/topology.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hs {

// The arm of a run's views: `stub` (the profile's forearm and dome), `long` (continued), or
// `auto`: long for sampled cameras (--views), stub for presets and camera files.
enum class ArmKind { kAuto, kStub, kLong };
const std::vector<std::string>& armNames(); // "auto", "stub", "long" (enum order)
ArmKind parseArm(const std::string& name);  // hs::Error naming the value and the names
// `kind` with auto resolved for a run with (sampled) or without sampled cameras, of a profile
// with or without a forearm (auto is the stub without one; long is then makeArmModel's error).
ArmKind resolveArm(ArmKind kind, bool sampled_cameras, bool has_forearm);

// How far past the forearm's end the long arm runs: beyond the frame of every camera setup
// (docs/sampling-and-cameras.md) and the range of every sensor model.
constexpr double kArmLengthMm = 4000;
// The arm's rings, mm past the forearm's end: short segments near the hand, longer away from it,
// so that the triangles that show beside the hand stay small (a rasterizer's plane equations of
// one 4 m triangle clipped at the camera would be set up from vertices far outside the image).
constexpr int kArmRings = 13;
constexpr double kArmRingMm[kArmRings] = {0,   25,  50,   100,  150,  250,         400,
                                          600, 900, 1400, 2000, 2800, kArmLengthMm};

// A run's scene with the long arm: the hand's mesh without the end dome, then the arm. Vertex
// ids: the mesh's (0 .. mesh_vertices - 1), then the ring at each of kArmRingMm (ring.size()
// each) and the far cap's centre.
struct ArmModel {
  size_t mesh_vertices = 0;
  std::vector<uint32_t> ring;             // the forearm's end ring: mesh vertices, in order
  uint32_t dome_vertex = 0;               // a vertex of the end dome off the ring (its side)
  std::vector<uint32_t> indices;          // counter-clockwise seen from outside (a right hand)
  std::vector<uint32_t> indices_mirrored; // the same, wound the other way (a left hand's own)
  std::vector<uint8_t> part_ids;          // per scene vertex
  size_t vertexCount() const { return mesh_vertices + kArmRings * ring.size() + 1; }
  size_t triangleCount() const { return indices.size() / 3; }
};

// The model of `topo` (a profile with a forearm; hs::Error otherwise), its ring ordered about the
// forearm's axis from `positions` (any evaluated right-hand pose of the run: the forearm is rigid
// in the hand's frame).
ArmModel makeArmModel(const Topology& topo, const float* positions);

// The scene's positions and normals (3 floats per vertex each) for one evaluated mesh in its own
// frame (`positions`, `normals`: mesh_vertices x 3; a mirrored hand's too); the arm runs along
// the forearm's axis in that mesh from its ring. Its normals are the ring's, without their
// component along the axis.
void armScene(const ArmModel& model, const float* positions, const float* normals,
              std::vector<float>& scene_positions, std::vector<float>& scene_normals);

} // namespace hs
