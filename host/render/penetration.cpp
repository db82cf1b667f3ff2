#include "host/render/penetration.h"

#include "host/util/vec3d.h"

#include "host/model/profile.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>
#include <utility>

namespace hs {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr uint32_t kLeafTriangles = 4;

using V3 = Vec3d;
V3 load(const float* positions, uint32_t v) {
  const float* p = positions + size_t(v) * 3;
  return {p[0], p[1], p[2]};
}

struct Box {
  double lo[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                  std::numeric_limits<double>::infinity()};
  double hi[3] = {-std::numeric_limits<double>::infinity(),
                  -std::numeric_limits<double>::infinity(),
                  -std::numeric_limits<double>::infinity()};
  void add(V3 p) {
    const double c[3] = {p.x, p.y, p.z};
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], c[k]), hi[k] = std::max(hi[k], c[k]);
  }
  void add(const Box& b) {
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], b.lo[k]), hi[k] = std::max(hi[k], b.hi[k]);
  }
  bool contains(V3 p) const {
    return p.x >= lo[0] && p.x <= hi[0] && p.y >= lo[1] && p.y <= hi[1] && p.z >= lo[2] &&
           p.z <= hi[2];
  }
  bool overlaps(const Box& b) const {
    for (int k = 0; k < 3; ++k)
      if (b.hi[k] < lo[k] || b.lo[k] > hi[k]) return false;
    return true;
  }
  // The ray from p along +axis (sign > 0) or -axis can meet what is inside the box.
  bool meetsRay(V3 p, int axis, int sign) const {
    const double c[3] = {p.x, p.y, p.z};
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    return c[u] >= lo[u] && c[u] <= hi[u] && c[v] >= lo[v] && c[v] <= hi[v] &&
           (sign > 0 ? c[axis] <= hi[axis] : c[axis] >= lo[axis]);
  }
  double distance2(V3 p) const {
    const double c[3] = {p.x, p.y, p.z};
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = std::max({lo[k] - c[k], 0.0, c[k] - hi[k]});
      d2 += d * d;
    }
    return d2;
  }
};

int partIndex(const char* name) {
  const std::vector<std::string>& names = partNames();
  const auto it = std::find(names.begin(), names.end(), name);
  assert(it != names.end());
  return int(it - names.begin());
}

// ---- Welding and boundary loops (once per run) -----------------------------------------------

// Weld ids: vertices with bit-equal positions (as values: -0 == +0) share one id.
std::vector<uint32_t> weldByPosition(const float* positions, size_t vertex_count) {
  std::vector<uint32_t> order(vertex_count);
  std::iota(order.begin(), order.end(), 0u);
  auto key = [&](uint32_t v) {
    const float* p = positions + size_t(v) * 3;
    return std::array<float, 3>{p[0], p[1], p[2]};
  };
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const auto ka = key(a), kb = key(b);
    return ka != kb ? ka < kb : a < b;
  });
  std::vector<uint32_t> weld(vertex_count);
  uint32_t id = 0;
  for (size_t i = 0; i < order.size(); ++i) {
    if (i > 0 && key(order[i]) != key(order[i - 1])) ++id;
    weld[order[i]] = id;
  }
  return weld;
}

struct DirectedEdge {
  uint32_t lo, hi;   // welded ids, lo < hi
  int direction;     // +1: the triangle runs lo -> hi, -1: hi -> lo
  uint32_t from, to; // vertex indices as the triangle runs
};

std::vector<DirectedEdge> weldedEdges(const std::vector<uint32_t>& tris,
                                      const std::vector<uint32_t>& weld) {
  std::vector<DirectedEdge> edges;
  edges.reserve(tris.size());
  for (size_t t = 0; t < tris.size(); t += 3)
    for (int k = 0; k < 3; ++k) {
      const uint32_t from = tris[t + size_t(k)], to = tris[t + size_t(k + 1) % 3];
      const uint32_t wf = weld[from], wt = weld[to];
      if (wf == wt) continue; // a degenerate edge has no boundary and no crossing
      edges.push_back({std::min(wf, wt), std::max(wf, wt), wf < wt ? 1 : -1, from, to});
    }
  std::sort(edges.begin(), edges.end(), [](const DirectedEdge& a, const DirectedEdge& b) {
    return std::tie(a.lo, a.hi, a.from, a.to) < std::tie(b.lo, b.hi, b.from, b.to);
  });
  return edges;
}

// Boundary loops of one part: the edges that no other triangle of the part shares, split into
// simple closed loops (a walk along the edges that cuts off a loop whenever it comes back to a
// welded vertex already on its path). Also decides whether triangles + fans form a closed
// surface.
void findLoops(PenetrationPart& part, const std::vector<uint32_t>& weld, uint32_t weld_count) {
  const std::vector<DirectedEdge> edges = weldedEdges(part.triangles, weld);
  std::vector<DirectedEdge> boundary;
  bool balanced = true; // every shared edge used as often in each direction
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    int net = 0;
    while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi)
      net += edges[j++].direction;
    if (j - i == 1)
      boundary.push_back(edges[i]);
    else if (net != 0)
      balanced = false;
    i = j;
  }

  // The boundary edges leaving each welded vertex, in the order of `boundary`.
  std::vector<uint32_t> by_start(boundary.size());
  std::iota(by_start.begin(), by_start.end(), 0u);
  auto start = [&](uint32_t e) { return weld[boundary[e].from]; };
  std::stable_sort(by_start.begin(), by_start.end(),
                   [&](uint32_t a, uint32_t b) { return start(a) < start(b); });
  std::vector<char> used(boundary.size(), 0);
  auto nextEdge = [&](uint32_t w) -> int64_t {
    auto it = std::lower_bound(by_start.begin(), by_start.end(), w,
                               [&](uint32_t e, uint32_t id) { return start(e) < id; });
    for (; it != by_start.end() && start(*it) == w; ++it)
      if (!used[*it]) return *it;
    return -1;
  };

  part.loop_edge_begin = {0};
  part.loop_vertex_begin = {0};
  // One loop from path edges [k, end): its edges and the start vertex of each (distinct in a
  // simple loop); an open chain (the walk stuck: not a closed surface) adds its last vertex.
  auto emit = [&](const std::vector<uint32_t>& path, size_t k, bool open) {
    for (size_t i = k; i < path.size(); ++i) {
      const DirectedEdge& e = boundary[path[i]];
      part.loop_edges.insert(part.loop_edges.end(), {e.from, e.to});
      part.loop_vertices.push_back(e.from);
    }
    if (open) part.loop_vertices.push_back(boundary[path.back()].to);
    part.loop_edge_begin.push_back(uint32_t(part.loop_edges.size() / 2));
    part.loop_vertex_begin.push_back(uint32_t(part.loop_vertices.size()));
  };
  constexpr uint32_t kOff = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> on_path(weld_count, kOff); // welded vertex -> its index in `vertices`
  std::vector<uint32_t> path, vertices;            // edges; their start vertices + the current
  for (uint32_t s = 0; s < boundary.size(); ++s) {
    if (used[s]) continue;
    vertices = {start(s)};
    on_path[start(s)] = 0;
    int64_t e = s;
    while (true) {
      used[size_t(e)] = 1;
      path.push_back(uint32_t(e));
      const uint32_t w = weld[boundary[size_t(e)].to];
      if (on_path[w] != kOff) { // back at a vertex of the path: cut off the loop from there
        const size_t k = on_path[w];
        emit(path, k, false);
        path.resize(k);
        for (size_t i = k + 1; i < vertices.size(); ++i) on_path[vertices[i]] = kOff;
        vertices.resize(k + 1);
        if (path.empty()) break;
      } else {
        on_path[w] = uint32_t(vertices.size());
        vertices.push_back(w);
      }
      e = nextEdge(w);
      if (e < 0) { // the boundary leaves w less often than it enters: not closed
        emit(path, 0, true);
        balanced = false;
        path.clear();
        break;
      }
    }
    for (uint32_t w : vertices) on_path[w] = kOff;
  }
  part.closed = balanced;
}

// ---- Bounding-volume hierarchy (grouping once per run, boxes per pose) ----------------------

void buildHierarchy(PenetrationPart& part, const float* positions) {
  const uint32_t count = uint32_t(part.triangles.size() / 3);
  if (count == 0) return;
  std::vector<V3> centre(count);
  for (uint32_t t = 0; t < count; ++t) {
    const uint32_t* v = &part.triangles[size_t(t) * 3];
    centre[t] =
        (1.0 / 3.0) * (load(positions, v[0]) + load(positions, v[1]) + load(positions, v[2]));
  }
  std::vector<uint32_t> order(count);
  std::iota(order.begin(), order.end(), 0u);
  part.nodes.assign(1, {0, count});
  // Split each node at the median of its triangles' centres along the widest axis.
  for (size_t n = 0; n < part.nodes.size(); ++n) {
    const uint32_t first = part.nodes[n].first, size = part.nodes[n].count;
    if (size <= kLeafTriangles) continue;
    Box box;
    for (uint32_t i = first; i < first + size; ++i) box.add(centre[order[i]]);
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (box.hi[k] - box.lo[k] > box.hi[axis] - box.lo[axis]) axis = k;
    auto coord = [&](uint32_t t) {
      return axis == 0 ? centre[t].x : axis == 1 ? centre[t].y : centre[t].z;
    };
    const uint32_t half = size / 2;
    std::nth_element(
        order.begin() + first, order.begin() + first + half, order.begin() + first + size,
        [&](uint32_t a, uint32_t b) { return coord(a) != coord(b) ? coord(a) < coord(b) : a < b; });
    const uint32_t child = uint32_t(part.nodes.size());
    part.nodes[n] = {child, 0};
    part.nodes.push_back({first, half});
    part.nodes.push_back({first + half, size - half});
  }
  std::vector<uint32_t> sorted(part.triangles.size());
  for (uint32_t i = 0; i < count; ++i)
    for (int k = 0; k < 3; ++k)
      sorted[size_t(i) * 3 + k] = part.triangles[size_t(order[i]) * 3 + k];
  part.triangles = std::move(sorted);
}

// ---- Per-pose geometry ---------------------------------------------------------------------

// Squared distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
double triangleDistance2(V3 p, V3 a, V3 b, V3 c) {
  auto d2 = [&](V3 q) { return dot(p - q, p - q); };
  const V3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2v = dot(ac, ap);
  if (d1 <= 0 && d2v <= 0) return d2(a);
  const V3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return d2(b);
  const double vc = d1 * d4 - d3 * d2v;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return d2(a + (d1 / (d1 - d3)) * ab);
  const V3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return d2(c);
  const double vb = d5 * d2v - d1 * d6;
  if (vb <= 0 && d2v >= 0 && d6 <= 0) return d2(a + (d2v / (d2v - d6)) * ac);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return d2(b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b));
  const double denom = 1.0 / (va + vb + vc);
  return d2(a + (vb * denom) * ab + (vc * denom) * ac);
}

constexpr int kTooClose = 2;

// A ray from a vertex along one axis, +1 or -1: coordinates rotated (cyclically, keeping
// orientation) so that the ray runs along the first, which is negated for sign -1 (a mirror:
// crossing signs flip back).
struct Ray {
  V3 origin;
  int axis, sign;
  V3 frame(V3 p) const {
    const double c[3] = {p.x, p.y, p.z};
    return {sign * c[axis], c[(axis + 1) % 3], c[(axis + 2) % 3]};
  }
};

// How the ray from q along +x (in its frame) crosses triangle abc: +1 leaving through it (the
// triangle faces +x), -1 entering, 0 missing it, or kTooClose when rounding could change the
// answer (the ray within rounding of an edge or vertex, or q within rounding of the triangle).
// `t`: on a crossing, its distance from q.
int rayCrossingX(V3 q, V3 a, V3 b, V3 c, double& t) {
  // Edge functions in the yz plane about q: twice the signed areas opposite a, b, c (barycentric
  // weights); the relative rounding error of each is a few ulps of its terms' magnitude.
  constexpr double kRel = 1e-10;
  const V3 qa = a - q, qb = b - q, qc = c - q;
  const double wa = qb.y * qc.z - qb.z * qc.y, ma = std::abs(qb.y * qc.z) + std::abs(qb.z * qc.y);
  const double wb = qc.y * qa.z - qc.z * qa.y, mb = std::abs(qc.y * qa.z) + std::abs(qc.z * qa.y);
  const double wc = qa.y * qb.z - qa.z * qb.y, mc = std::abs(qa.y * qb.z) + std::abs(qa.z * qb.y);
  auto side = [](double w, double m) { return w > kRel * m ? 1 : w < -kRel * m ? -1 : 0; };
  const int sa = side(wa, ma), sb = side(wb, mb), sc = side(wc, mc);
  if ((sa > 0 || sb > 0 || sc > 0) && (sa < 0 || sb < 0 || sc < 0)) return 0;
  if (sa == 0 || sb == 0 || sc == 0) return kTooClose;
  t = (wa * qa.x + wb * qb.x + wc * qc.x) / (wa + wb + wc);
  if (std::abs(t) <= 1e-5 * (std::abs(qa.x) + std::abs(qb.x) + std::abs(qc.x)) + 1e-9)
    return kTooClose;
  return t > 0 ? sa : 0;
}

// Slab directions beyond the box's axes (with them a 26-DOP): the part's extent along each.
// Everything inside the part's closed surface lies inside the convex hull of its vertices
// (outside it, the winding number of any surface spanned by them is at most 1/2), so inside
// every slab: a cull as exact as the box's, much tighter for a bone not along an axis.
constexpr int kSlabs = 10;
constexpr double kSlab[kSlabs][3] = {{1, 1, 0},  {1, -1, 0}, {1, 0, 1},  {1, 0, -1}, {0, 1, 1},
                                     {0, 1, -1}, {1, 1, 1},  {1, 1, -1}, {1, -1, 1}, {-1, 1, 1}};
// Slack for the rounding of the dot products (mm; a cull only needs to be conservative).
constexpr double kSlabSlack = 1e-6;

double slabCoord(V3 p, int k) {
  return kSlab[k][0] * p.x + kSlab[k][1] * p.y + kSlab[k][2] * p.z;
}

// One part in one pose: boxes of the hierarchy's nodes, the fans' centroids and boxes, and its
// extent along the slab directions.
struct PosedPart {
  std::vector<Box> node_box;
  std::vector<V3> centroid;
  std::vector<Box> loop_box;
  Box box; // everything: triangles and fans
  double slab_lo[kSlabs], slab_hi[kSlabs];
  bool inSlabs(V3 p) const {
    for (int k = 0; k < kSlabs; ++k) {
      const double c = slabCoord(p, k);
      if (c < slab_lo[k] - kSlabSlack || c > slab_hi[k] + kSlabSlack) return false;
    }
    return true;
  }
  bool slabsOverlap(const PosedPart& o) const {
    for (int k = 0; k < kSlabs; ++k)
      if (o.slab_hi[k] < slab_lo[k] - kSlabSlack || o.slab_lo[k] > slab_hi[k] + kSlabSlack)
        return false;
    return true;
  }
};

void posePart(PosedPart& out, const PenetrationPart& part, const float* positions) {
  out.node_box.assign(part.nodes.size(), Box());
  for (size_t n = part.nodes.size(); n-- > 0;) {
    const PenetrationPart::Node& node = part.nodes[n];
    Box& box = out.node_box[n];
    if (node.count == 0) {
      box.add(out.node_box[node.first]);
      box.add(out.node_box[node.first + 1]);
      continue;
    }
    for (size_t i = size_t(node.first) * 3; i < size_t(node.first + node.count) * 3; ++i)
      box.add(load(positions, part.triangles[i]));
  }
  out.box = part.nodes.empty() ? Box() : out.node_box[0];
  const size_t loops = part.loop_vertex_begin.size() - 1;
  out.centroid.assign(loops, {0, 0, 0});
  out.loop_box.assign(loops, Box());
  for (size_t l = 0; l < loops; ++l) {
    V3 sum{0, 0, 0};
    for (uint32_t i = part.loop_vertex_begin[l]; i < part.loop_vertex_begin[l + 1]; ++i) {
      const V3 p = load(positions, part.loop_vertices[i]);
      sum = sum + p;
      out.loop_box[l].add(p);
    }
    out.centroid[l] =
        (1.0 / double(part.loop_vertex_begin[l + 1] - part.loop_vertex_begin[l])) * sum;
    out.loop_box[l].add(out.centroid[l]);
    out.box.add(out.loop_box[l]);
  }
  for (int k = 0; k < kSlabs; ++k) {
    out.slab_lo[k] = std::numeric_limits<double>::infinity();
    out.slab_hi[k] = -std::numeric_limits<double>::infinity();
  }
  for (uint32_t v : part.vertices) {
    const V3 p = load(positions, v);
    for (int k = 0; k < kSlabs; ++k) {
      const double c = slabCoord(p, k);
      out.slab_lo[k] = std::min(out.slab_lo[k], c);
      out.slab_hi[k] = std::max(out.slab_hi[k], c);
    }
  }
}

// Generalized winding number of the part's closed surface (triangles + fans) about p, summed
// over every triangle: the brute-force definition.
double windingBySolidAngles(const PenetrationPart& part, const PosedPart& posed,
                            const float* positions, V3 p) {
  double omega = 0;
  for (size_t i = 0; i < part.triangles.size(); i += 3)
    omega +=
        solidAngle(p, load(positions, part.triangles[i]), load(positions, part.triangles[i + 1]),
                   load(positions, part.triangles[i + 2]));
  for (size_t l = 0; l + 1 < part.loop_edge_begin.size(); ++l)
    for (uint32_t e = part.loop_edge_begin[l]; e < part.loop_edge_begin[l + 1]; ++e)
      omega += solidAngle(p, posed.centroid[l], load(positions, part.loop_edges[size_t(e) * 2 + 1]),
                          load(positions, part.loop_edges[size_t(e) * 2]));
  return omega / (4 * kPi);
}

// Whether p is inside the part's closed surface. When it is and the answer came from a ray,
// `bound2` is the squared distance to the ray's nearest crossing of one of the part's own
// triangles (a point of its surface: the depth is at most that), else infinity.
bool insidePart(const PenetrationPart& part, const PosedPart& posed, const float* positions, V3 p,
                std::vector<uint32_t>& stack, double& bound2) {
  bound2 = std::numeric_limits<double>::infinity();
  if (!posed.box.contains(p) || !posed.inSlabs(p)) return false; // outside the convex hull
  if (!part.closed) return windingBySolidAngles(part, posed, positions, p) > 0.5;
  // A closed surface's winding number is an integer off the surface: the signed count of a
  // ray's crossings, exact unless a crossing is too close to call. The ray leaves the part's box
  // by its nearest face (the fewest triangles on its way).
  Ray ray{p, 0, 1};
  double exit = std::numeric_limits<double>::infinity();
  const double c[3] = {p.x, p.y, p.z};
  for (int k = 0; k < 3; ++k)
    for (int sign : {1, -1}) {
      const double to_face = sign > 0 ? posed.box.hi[k] - c[k] : c[k] - posed.box.lo[k];
      if (to_face < exit) exit = to_face, ray.axis = k, ray.sign = sign;
    }
  const V3 q = ray.frame(p);
  int winding = 0;
  double nearest = std::numeric_limits<double>::infinity();
  bool too_close = false;
  auto count = [&](V3 a, V3 b, V3 c, bool own) { // own: one of B's triangles, not a fan's
    double t = 0;
    const int crossing = rayCrossingX(q, ray.frame(a), ray.frame(b), ray.frame(c), t);
    if (crossing == kTooClose) {
      too_close = true;
    } else if (crossing != 0) {
      winding += ray.sign * crossing;
      if (own) nearest = std::min(nearest, t);
    }
  };

  stack.clear();
  stack.push_back(0);
  while (!stack.empty() && !too_close) {
    const uint32_t n = stack.back();
    stack.pop_back();
    if (!posed.node_box[n].meetsRay(p, ray.axis, ray.sign)) continue;
    const PenetrationPart::Node& node = part.nodes[n];
    if (node.count == 0) {
      stack.push_back(node.first);
      stack.push_back(node.first + 1);
      continue;
    }
    for (size_t i = size_t(node.first) * 3; i < size_t(node.first + node.count) * 3; i += 3)
      count(load(positions, part.triangles[i]), load(positions, part.triangles[i + 1]),
            load(positions, part.triangles[i + 2]), true);
  }
  for (size_t l = 0; l + 1 < part.loop_edge_begin.size() && !too_close; ++l) {
    if (!posed.loop_box[l].meetsRay(p, ray.axis, ray.sign)) continue;
    for (uint32_t e = part.loop_edge_begin[l]; e < part.loop_edge_begin[l + 1]; ++e)
      count(posed.centroid[l], load(positions, part.loop_edges[size_t(e) * 2 + 1]),
            load(positions, part.loop_edges[size_t(e) * 2]), false);
  }
  if (too_close) return windingBySolidAngles(part, posed, positions, p) > 0.5;
  bound2 = nearest * nearest;
  return winding > 0;
}

// Squared distance from p to the part's triangles when it exceeds `floor2`; otherwise some
// value <= floor2 (the search stops at the first triangle that close).
double distance2Above(const PenetrationPart& part, const PosedPart& posed, const float* positions,
                      V3 p, double floor2, std::vector<uint32_t>& stack) {
  double best = std::numeric_limits<double>::infinity();
  stack.clear();
  stack.push_back(0);
  while (!stack.empty()) {
    const uint32_t n = stack.back();
    stack.pop_back();
    if (posed.node_box[n].distance2(p) >= best) continue;
    const PenetrationPart::Node& node = part.nodes[n];
    if (node.count == 0) {
      // Nearer child last: searched first.
      const uint32_t c0 = node.first, c1 = node.first + 1;
      const bool near0 = posed.node_box[c0].distance2(p) <= posed.node_box[c1].distance2(p);
      stack.push_back(near0 ? c1 : c0);
      stack.push_back(near0 ? c0 : c1);
      continue;
    }
    for (size_t i = size_t(node.first) * 3; i < size_t(node.first + node.count) * 3; i += 3) {
      best = std::min(best, triangleDistance2(p, load(positions, part.triangles[i]),
                                              load(positions, part.triangles[i + 1]),
                                              load(positions, part.triangles[i + 2])));
      if (best <= floor2) return best;
    }
  }
  return best;
}

} // namespace

PenetrationModel makePenetrationModel(const float* positions, size_t vertex_count,
                                      const uint32_t* indices, size_t triangle_count,
                                      const uint8_t* vertex_part, int part_count,
                                      const int* part_body) {
  PenetrationModel model;
  model.vertex_count = vertex_count;
  model.parts.resize(size_t(part_count));
  for (int q = 0; q < part_count; ++q) model.parts[size_t(q)].body = part_body ? part_body[q] : q;
  for (size_t t = 0; t < triangle_count; ++t) {
    const uint32_t* v = indices + t * 3;
    const int q = vertex_part[v[0]];
    assert(q < part_count && vertex_part[v[1]] == q && vertex_part[v[2]] == q);
    model.parts[size_t(q)].triangles.insert(model.parts[size_t(q)].triangles.end(), v, v + 3);
  }

  const std::vector<uint32_t> weld = weldByPosition(positions, vertex_count);
  const uint32_t weld_count =
      vertex_count == 0 ? 0 : *std::max_element(weld.begin(), weld.end()) + 1;
  // Per part: which weld ids its surface has (the smallest vertex index for each).
  constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  std::vector<std::vector<uint32_t>> on_part(static_cast<size_t>(part_count));
  for (int q = 0; q < part_count; ++q) {
    PenetrationPart& part = model.parts[size_t(q)];
    std::vector<uint32_t>& first = on_part[size_t(q)];
    first.assign(weld_count, kNone);
    for (uint32_t v : part.triangles) first[weld[v]] = std::min(first[weld[v]], v);
    for (uint32_t v : first)
      if (v != kNone) part.vertices.push_back(v);
    std::sort(part.vertices.begin(), part.vertices.end());
    findLoops(part, weld, weld_count);
    buildHierarchy(part, positions);
  }

  model.candidates.resize(size_t(part_count) * size_t(part_count));
  for (int a = 0; a < part_count; ++a)
    for (int b = 0; b < part_count; ++b) {
      if (a == b) continue;
      std::vector<uint32_t>& list = model.candidates[size_t(a) * size_t(part_count) + size_t(b)];
      for (uint32_t v : model.parts[size_t(a)].vertices)
        if (on_part[size_t(b)][weld[v]] == kNone) list.push_back(v);
    }
  return model;
}

int penetrationPart(const PatchInfo& patch) {
  static const int forearm = partIndex("forearm"), hypothenar = partIndex("hypothenar"),
                   thenar = partIndex("thenar"), palm = partIndex("palm"),
                   collar = partIndex("thumb_metacarpal");
  if (patch.part == forearm || patch.part == hypothenar) return palm;
  if (patch.part == thenar) return collar;
  return patch.part;
}

PenetrationModel makePenetrationModel(const Topology& topo, const float* positions) {
  const size_t per_patch = size_t(topo.grid) * size_t(topo.grid);
  assert(topo.vertex_count == topo.patches.size() * per_patch);
  const int part_count = int(partNames().size());
  std::vector<uint8_t> vertex_part(topo.vertex_count);
  std::vector<int> part_body(size_t(part_count), -1);
  for (size_t v = 0; v < topo.vertex_count; ++v) {
    const PatchInfo& patch = topo.patches[v / per_patch];
    const int q = penetrationPart(patch);
    vertex_part[v] = uint8_t(q);
    assert(part_body[size_t(q)] < 0 || part_body[size_t(q)] == patch.body);
    part_body[size_t(q)] = patch.body;
  }
  return makePenetrationModel(positions, topo.vertex_count, topo.indices.data(),
                              topo.triangle_count, vertex_part.data(), part_count,
                              part_body.data());
}

Penetration measurePenetration(const PenetrationModel& model, const float* positions) {
  const size_t n = model.parts.size();
  std::vector<PosedPart> posed(n);
  for (size_t q = 0; q < n; ++q) posePart(posed[q], model.parts[q], positions);

  Penetration result;
  double best2 = 0; // squared depth of the deepest vertex so far
  std::vector<uint32_t> stack;
  for (size_t a = 0; a < n; ++a)
    for (size_t b = 0; b < n; ++b) {
      if (a == b || model.parts[a].vertices.empty() || model.parts[b].nodes.empty() ||
          !posed[a].box.overlaps(posed[b].box) || !posed[a].slabsOverlap(posed[b]))
        continue;
      for (uint32_t v : model.candidates[a * n + b]) {
        const V3 p = load(positions, v);
        double bound2 = 0;
        if (!insidePart(model.parts[b], posed[b], positions, p, stack, bound2)) continue;
        if (bound2 <= best2) continue; // the ray met B's surface closer than the deepest so far
        const double d2 = distance2Above(model.parts[b], posed[b], positions, p, best2, stack);
        if (d2 > best2) {
          best2 = d2;
          result = {std::sqrt(d2), model.parts[a].body, model.parts[b].body, int(a),
                    int(b),        int64_t(v)};
        }
      }
    }
  return result;
}

std::string penetrationPartName(int part) {
  const int n = int(partNames().size());
  if (part >= 0 && part < n) return partNames()[size_t(part)];
  if (part >= n && part < 2 * n) return "left_" + partNames()[size_t(part - n)]; // a second hand
  return "part" + std::to_string(part);
}

std::string penetrationBodyName(int body) {
  if (body >= kNumBodies && body < 2 * kNumBodies) // a second hand's
    return "left_" + penetrationBodyName(body - kNumBodies);
  if (body >= 0 && body < HS_NUM_CHAINS) return chainNames()[size_t(body)];
  return body == kPalmBody ? "palm" : "body" + std::to_string(body);
}

} // namespace hs
