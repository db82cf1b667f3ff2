// handsynth: interpenetration of the hand's bodies (PatchInfo::body): how deep the tessellated
// surface of one body reaches inside another, per pose.
//
// Definition. The measuring units are the hand's parts (PenetrationModel::parts): each movable
// bone of a finger or the thumb (its two patches; the distal bone with its tip cap), and the
// palm body's two parts: `palm` (the palm sheet, its forearm and end dome, or the tubes' fixed
// bones and wrist domes) and, with the palm sheet, `thumb_metacarpal` (the thumb collar: its
// dorsal half and the thenar eminence). For each ordered pair of distinct parts (A, B), of the
// same body or not, and each vertex of A (one per distinct position among the vertices of A's
// triangles) that is not a vertex of B's surface (the rings where two parts meet), the vertex
// is inside B when the generalized winding number of B's closed surface about it is > 0.5; its
// depth is then its unsigned distance to B's own triangles. The penetration of the pose is the
// largest depth over all pairs and vertices (0 mm when no vertex is inside another part),
// reported with its parts (A, B) and their bodies (a fold within one body: inner == outer).
// Neighbouring parts are measured as any other pair: a joint closes each side with its own fan
// (the ring they share), so a straight or moderately flexed joint puts no vertex of one side
// inside the other, and a fold (a joint flexed past the point where its far side's surface
// crosses the ring's fan, a phalanx passing into another, the collar through the palm sheet)
// has its real depth.
// B's closed surface: B's triangles plus, for each boundary loop of B, a fan of triangles from
// the loop's centroid (the mean of its distinct vertices, in this pose) that closes it. The
// loops: the edges of B's triangles that no other triangle of B shares, after welding vertices
// by exact position, split into simple closed loops (a loop through one welded vertex twice,
// as the palm's knuckle rings that share their web points, is one loop per ring). The loops
// are found once per run, from one evaluated pose (they are topological). Overlapping closed
// pieces of one part (the tube palm's five tubes) count as inside wherever any of them
// encloses the vertex.
//
// Exactness. measurePenetration gives the brute-force answer (every vertex against every
// triangle, solid angles summed), not an approximation: bounding-box culls are conservative;
// when a part with its fans is a closed surface (every welded edge used as often in each
// direction) its winding number is an integer off the surface and is counted with a ray's
// signed crossings, falling back to the solid-angle sum whenever a crossing is too close to
// call (the ray grazing an edge or vertex, the vertex on the surface); a part that is not
// closed always uses the solid-angle sum. Depths agree with the brute force to rounding.
// The measure is of the mesh it is given; the runs measure every pose at one fixed
// tessellation (kPenetrationTess, host/job/pipeline.h), whatever their own.
#pragma once

#include "host/model/topology.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hs {

// The deepest vertex of one part inside another.
struct Penetration {
  double depth_mm = 0; // 0: no vertex of any part is inside another
  int inner = -1;      // the body of A, the part whose vertex is inside (-1 when depth_mm == 0)
  int outer = -1;      // the body of B, the part it is inside (-1 when depth_mm == 0)
  int inner_part = -1; // A (an index into PenetrationModel::parts; -1 when depth_mm == 0)
  int outer_part = -1; // B
  int64_t vertex = -1; // the vertex of A (mesh index; the smallest of its welded copies)
};

// One part's surface, fixed for the run (indices refer to the mesh's vertices).
struct PenetrationPart {
  struct Node {                     // bounding-volume hierarchy over `triangles`, built on the
    uint32_t first = 0;             // reference pose, its boxes refitted per pose; leaf: triangles
    uint32_t count = 0;             // [first, first + count); inner (count == 0): children first
  };                                // and first + 1; nodes[0] the root, children after parents
  std::vector<uint32_t> triangles;  // 3 vertex indices per triangle, in the hierarchy's order
  std::vector<Node> nodes;          // empty when the body has no triangles
  std::vector<uint32_t> loop_edges; // closing fans: 2 vertex indices per boundary edge (u, v as
                                    // in B's triangle; its fan triangle is centroid, v, u)
  std::vector<uint32_t> loop_vertices;                      // the distinct vertices of each loop
  std::vector<uint32_t> loop_edge_begin, loop_vertex_begin; // loops + 1 offsets each
  std::vector<uint32_t> vertices; // one vertex per distinct position of the part's triangles
  bool closed = false;            // triangles + fans form a closed surface (ray crossings apply)
  int body = -1;                  // the body the part belongs to (Penetration::inner, outer)
};

// The run's fixed data for measurePenetration; read-only after construction.
struct PenetrationModel {
  size_t vertex_count = 0;
  std::vector<PenetrationPart> parts;
  // candidates[a * parts.size() + b]: the vertices of part a (of parts[a].vertices) that are
  // not on part b's surface.
  std::vector<std::vector<uint32_t>> candidates;
};

// The model of a triangle soup whose vertices each belong to one part.
//   positions: vertex_count x 3 floats (mm) of one evaluated pose (for welding and the
//   hierarchy's grouping); indices: triangle_count x 3, counter-clockwise seen from outside;
//   vertex_part: vertex_count part ids in 0..part_count-1 (a triangle's three vertices share
//   one); part_body: part_count body ids (null: each part its own body, body = part id).
PenetrationModel makePenetrationModel(const float* positions, size_t vertex_count,
                                      const uint32_t* indices, size_t triangle_count,
                                      const uint8_t* vertex_part, int part_count,
                                      const int* part_body = nullptr);
// The hand's model: parts by penetrationPart (partNames() ids, partNames().size() of them, unused
// ids empty), bodies from topo.patches[p].body; `positions` of one evaluated pose
// (topo.vertex_count x 3 floats, mm).
PenetrationModel makePenetrationModel(const Topology& topo, const float* positions);

// The measuring part of a patch of the hand: its part id (partNames()), with the palm sheet's
// regions `forearm` and `hypothenar` in `palm` and the collar's `thenar` in
// `thumb_metacarpal` (the collar).
int penetrationPart(const PatchInfo& patch);

// The pose's penetration (see the definition above). positions: model.vertex_count x 3 floats,
// mm, the same mesh layout as the model's. Deterministic; safe to call from many threads at
// once with one model (it allocates its own scratch).
Penetration measurePenetration(const PenetrationModel& model, const float* positions);

// "thumb" .. "little" for bodies 0..4, "palm" for kPalmBody; a second hand's (kNumBodies +
// those, host/job/two_hands.h) with "left_" in front.
std::string penetrationBodyName(int body);
// The hand's part names: partNames()[part] ("index_distal", "palm", "thumb_metacarpal": with the
// palm sheet, the thumb collar); a second hand's (partNames().size() + those) with "left_".
std::string penetrationPartName(int part);

} // namespace hs
