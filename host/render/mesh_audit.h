// handsynth: an exact, independent audit of a triangle mesh, for tests (it changes no output):
// triangle pairs that cross each other, triangles whose normal points into the mesh's volume,
// the enclosed volume and the sharp edges. Slow and simple on purpose; it shares no code with
// the product's own measures (host/render/penetration.h measures cross-body vertex depth only).
//
// The mesh: positions (x, y, z floats, mm), triangles (3 uint32 indices each, counter-clockwise
// seen from outside) and, optionally, a body id per vertex. Welding: vertices at bit-identical
// positions are one vertex (the hand's patches duplicate their boundary vertices exactly).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace hs {

struct AuditMesh {
  const float* positions = nullptr; // vertex_count x 3
  size_t vertex_count = 0;
  const uint32_t* indices = nullptr; // triangle_count x 3
  size_t triangle_count = 0;
  const uint8_t* vertex_body = nullptr; // optional, per vertex; a triangle's body is its first
                                        // vertex's
};

// ---- Self-intersections -------------------------------------------------------------------
// Every unordered pair of triangles (a < b) whose closed point sets meet, EXCEPT pairs that are
// skipped: (1) pairs sharing a vertex, by index or after welding (neighbours in a fan always meet
// at that vertex; that contact is the mesh's connectivity, not a fault), and (2) pairs with a
// degenerate triangle (exactly zero cross product of two edges in double: no plane to test).
// Candidate pairs come from a uniform grid over the triangles' bounding boxes (each pair tested
// once, in the cell holding the low corner of the boxes' overlap); each is decided by
// trianglesIntersect.
struct IntersectingPair {
  uint32_t a = 0, b = 0; // triangle indices, a < b
  bool same_body = true; // both triangles' bodies equal (always true without vertex_body)
};
struct SelfIntersections {
  size_t count = 0, same_body = 0, cross_body = 0;
  std::vector<IntersectingPair> pairs; // the first max_pairs pairs, by (a, b)
};
SelfIntersections selfIntersections(const AuditMesh& mesh, size_t max_pairs = 1000);

// Two triangles (3 x xyz, double) share at least one point. Orientation predicates in double
// (Guigue-Devillers style: signs of 3x3 determinants); a determinant counts as zero when its
// magnitude is <= kAuditTolerance * L^3, L the largest extent of the pair's bounding box, so
// touching (a vertex on the other's plane or edge, coplanar overlap, shared edges between
// unwelded copies) counts as meeting. Coplanar pairs (all three of one triangle's vertices on the
// other's plane within tolerance) are decided in 2D on the plane's dominant axes: an edge pair
// crossing or a vertex of one inside the other.
constexpr double kAuditTolerance = 1e-12;
bool trianglesIntersect(const double p[3][3], const double q[3][3]);

// ---- Inward normals -----------------------------------------------------------------------
// A triangle is flipped when its geometric normal (edge1 x edge2) points into the volume the
// closed mesh encloses: the point c + d n (c its centroid, n its unit normal, d = 1e-4 x the
// square root of twice its area) is inside the mesh. Inside is decided by ray-crossing parity
// over all triangles (O(F) per query; retried along another fixed direction when a crossing is
// within 1e-9 of an edge in barycentric terms or of the ray's origin), which does not depend on
// any triangle's orientation. (The generalized winding number windingNumber cannot decide this
// by itself: near a triangle, the triangle's own solid angle jumps by exactly 1 across it in its
// own normal's direction, flipped or not.) The result also gives the winding number at the same
// point, which for a consistently oriented closed mesh is ~0 outside and ~1 inside.
// `stride` > 1 checks only triangles 0, stride, 2 stride, ... (big meshes).
struct FlippedTriangles {
  size_t checked = 0;
  std::vector<uint32_t> flipped; // triangle indices, ascending
  size_t winding_disagrees = 0;  // checked triangles whose winding number at the point is
                                 // on the other side of 0.5 from the parity's answer
};
FlippedTriangles flippedTriangles(const AuditMesh& mesh, size_t stride = 1);

// The same question asked of each body alone (mesh.vertex_body required): a triangle is flipped
// when the point c + d n is inside its own body, by ray-crossing parity over that body's triangles
// closed at its open rings. Contacts with other bodies (a finger resting in the palm, within the
// sampler's allowance) then do not count, as they do over the whole mesh (parity is odd inside a
// part of one body overlapped by another); a body folding into itself still does. Closing: each
// body's boundary (welded edges only one of its triangles uses, directed as that triangle runs;
// a reversed triangle leaves the boundary as it is) is cut into cycles, each capped by a fan to the
// cycle's centroid, the fan's winding the opposite of the boundary's. A body whose boundary has a
// vertex with two outgoing boundary edges (the palm: neighbouring knuckle rings share the web
// points) is capped instead with the reversed fans of the other bodies' cycles that run along its
// boundary; a boundary edge no cycle covers counts the body in `unclosed` (its triangles are still
// checked, against an open body). Rays are cast through a grid of the body's triangles projected
// along each direction (the same answers as testing every triangle).
struct BodyFlips {
  size_t checked = 0;
  std::vector<uint32_t> flipped; // triangle indices, ascending
  size_t bodies = 0;             // bodies with at least one triangle
  size_t unclosed = 0;           // bodies whose boundary could not be capped completely
};
BodyFlips flippedTrianglesPerBody(const AuditMesh& mesh, size_t stride = 1);

// Generalized winding number of the mesh about `point` (sum of signed solid angles / 4 pi, Van
// Oosterom-Strackee), positive inside a counter-clockwise-from-outside closed surface.
double windingNumber(const AuditMesh& mesh, const double point[3]);

// ---- Volume, edges ------------------------------------------------------------------------
// Signed enclosed volume (mm^3), divergence theorem: sum over triangles of a . (b x c) / 6.
double enclosedVolume(const AuditMesh& mesh);

// Edges of the welded mesh with exactly two triangles whose unit normals differ by more than
// `angle_rad` (0 for a flat edge, pi for a fold back onto itself). Edges used by one triangle or
// by more than two are not sharp edges; they are counted in `open_or_nonmanifold`.
struct SharpEdge {
  uint32_t v0 = 0, v1 = 0; // welded representatives (lowest vertex index at that position)
  double angle_rad = 0;
};
struct SharpEdges {
  std::vector<SharpEdge> edges; // by (v0, v1)
  size_t edge_count = 0;        // distinct welded edges
  size_t open_or_nonmanifold = 0;
};
SharpEdges sharpEdges(const AuditMesh& mesh, double angle_rad);

} // namespace hs
