#include "host/render/mesh_audit.h"

#include "host/util/vec3d.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <unordered_map>
#include <utility>

namespace hs {
namespace {

using V3 = std::array<double, 3>;

V3 sub(const V3& a, const V3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const V3& a, const V3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
double norm(const V3& a) {
  return std::sqrt(dot(a, a));
}

V3 vertex(const AuditMesh& m, uint32_t v) {
  const float* p = m.positions + size_t(v) * 3;
  return {double(p[0]), double(p[1]), double(p[2])};
}
std::array<V3, 3> triangle(const AuditMesh& m, size_t t) {
  const uint32_t* i = m.indices + t * 3;
  return {vertex(m, i[0]), vertex(m, i[1]), vertex(m, i[2])};
}

// Per vertex: the lowest vertex index at a bit-identical position.
std::vector<uint32_t> weldIds(const AuditMesh& m) {
  std::map<std::array<uint32_t, 3>, uint32_t> first;
  std::vector<uint32_t> weld(m.vertex_count);
  for (size_t v = 0; v < m.vertex_count; ++v) {
    std::array<uint32_t, 3> key;
    std::memcpy(key.data(), m.positions + v * 3, sizeof key);
    weld[v] = first.emplace(key, uint32_t(v)).first->second;
  }
  return weld;
}

// ---- Predicates with a tolerance ----------------------------------------------------------

struct Sign {
  double tol;
  int operator()(double x) const { return x > tol ? 1 : (x < -tol ? -1 : 0); }
};

double orient3d(const V3& a, const V3& b, const V3& c, const V3& d) {
  return dot(sub(b, a), cross(sub(c, a), sub(d, a)));
}

struct P2 {
  double x, y;
};
double orient2d(const P2& a, const P2& b, const P2& c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

bool segmentsMeet2d(const P2& a, const P2& b, const P2& c, const P2& d, const Sign& s) {
  const int o1 = s(orient2d(a, b, c)), o2 = s(orient2d(a, b, d));
  const int o3 = s(orient2d(c, d, a)), o4 = s(orient2d(c, d, b));
  if (o1 == 0 && o2 == 0) { // collinear: overlap of the projections on both axes
    return std::max(std::min(a.x, b.x), std::min(c.x, d.x)) <=
               std::min(std::max(a.x, b.x), std::max(c.x, d.x)) &&
           std::max(std::min(a.y, b.y), std::min(c.y, d.y)) <=
               std::min(std::max(a.y, b.y), std::max(c.y, d.y));
  }
  return o1 * o2 <= 0 && o3 * o4 <= 0;
}

bool pointInTriangle2d(const P2& p, const P2 t[3], const Sign& s) {
  const int a = s(orient2d(t[0], t[1], p)), b = s(orient2d(t[1], t[2], p)),
            c = s(orient2d(t[2], t[0], p));
  return (a >= 0 && b >= 0 && c >= 0) || (a <= 0 && b <= 0 && c <= 0);
}

// Drops the axis of the normal's largest component.
P2 project(const V3& p, int drop) {
  return drop == 0 ? P2{p[1], p[2]} : (drop == 1 ? P2{p[2], p[0]} : P2{p[0], p[1]});
}
int dominantAxis(const V3& n) {
  const double x = std::fabs(n[0]), y = std::fabs(n[1]), z = std::fabs(n[2]);
  return x >= y && x >= z ? 0 : (y >= z ? 1 : 2);
}

// Polygons of na and nb points (2 or 3) in 2D: do they meet?
bool polygonsMeet2d(const P2* a, int na, const P2* b, int nb, const Sign& s) {
  const int ea = na == 2 ? 1 : na, eb = nb == 2 ? 1 : nb;
  for (int i = 0; i < ea; ++i)
    for (int j = 0; j < eb; ++j)
      if (segmentsMeet2d(a[i], a[(i + 1) % na], b[j], b[(j + 1) % nb], s)) return true;
  if (nb == 3 && pointInTriangle2d(a[0], b, s)) return true;
  if (na == 3 && pointInTriangle2d(b[0], a, s)) return true;
  return false;
}

// Segment [a, b] against triangle t (closed sets).
bool segmentMeetsTriangle(const V3& a, const V3& b, const std::array<V3, 3>& t, const V3& n,
                          const Sign& s3, const Sign& s2) {
  const int sa = s3(orient3d(t[0], t[1], t[2], a)), sb = s3(orient3d(t[0], t[1], t[2], b));
  if (sa * sb > 0) return false;
  if (sa == 0 && sb == 0) { // the segment lies in the triangle's plane
    const int drop = dominantAxis(n);
    const P2 seg[2] = {project(a, drop), project(b, drop)};
    const P2 tri[3] = {project(t[0], drop), project(t[1], drop), project(t[2], drop)};
    return polygonsMeet2d(seg, 2, tri, 3, s2);
  }
  const int o1 = s3(orient3d(a, b, t[0], t[1])), o2 = s3(orient3d(a, b, t[1], t[2])),
            o3 = s3(orient3d(a, b, t[2], t[0]));
  return (o1 >= 0 && o2 >= 0 && o3 >= 0) || (o1 <= 0 && o2 <= 0 && o3 <= 0);
}

} // namespace

bool trianglesIntersect(const double pd[3][3], const double qd[3][3]) {
  std::array<V3, 3> p, q;
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = hi[k] = pd[0][k];
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      p[size_t(i)][size_t(k)] = pd[i][k];
      q[size_t(i)][size_t(k)] = qd[i][k];
      lo[k] = std::min({lo[k], pd[i][k], qd[i][k]});
      hi[k] = std::max({hi[k], pd[i][k], qd[i][k]});
    }
  const double L = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  const Sign s3{kAuditTolerance * L * L * L}, s2{kAuditTolerance * L * L};
  const V3 np = cross(sub(p[1], p[0]), sub(p[2], p[0]));
  const V3 nq = cross(sub(q[1], q[0]), sub(q[2], q[0]));
  int dq[3], dp[3];
  for (size_t i = 0; i < 3; ++i) {
    dq[i] = s3(orient3d(p[0], p[1], p[2], q[i]));
    dp[i] = s3(orient3d(q[0], q[1], q[2], p[i]));
  }
  if (dq[0] == dq[1] && dq[1] == dq[2] && dq[0] != 0) return false;
  if (dp[0] == dp[1] && dp[1] == dp[2] && dp[0] != 0) return false;
  if ((dq[0] == 0 && dq[1] == 0 && dq[2] == 0) || (dp[0] == 0 && dp[1] == 0 && dp[2] == 0)) {
    const int drop = dominantAxis(norm(np) >= norm(nq) ? np : nq);
    const P2 a[3] = {project(p[0], drop), project(p[1], drop), project(p[2], drop)};
    const P2 b[3] = {project(q[0], drop), project(q[1], drop), project(q[2], drop)};
    return polygonsMeet2d(a, 3, b, 3, s2);
  }
  for (size_t i = 0; i < 3; ++i) {
    if (segmentMeetsTriangle(p[i], p[(i + 1) % 3], q, nq, s3, s2)) return true;
    if (segmentMeetsTriangle(q[i], q[(i + 1) % 3], p, np, s3, s2)) return true;
  }
  return false;
}

SelfIntersections selfIntersections(const AuditMesh& m, size_t max_pairs) {
  SelfIntersections out;
  const size_t F = m.triangle_count;
  if (F < 2) return out;
  const std::vector<uint32_t> weld = weldIds(m);
  std::vector<std::array<V3, 3>> tris(F);
  std::vector<V3> lo(F), hi(F);
  std::vector<char> degenerate(F, 0);
  V3 glo = {1e300, 1e300, 1e300}, ghi = {-1e300, -1e300, -1e300};
  double extent_sum = 0;
  for (size_t t = 0; t < F; ++t) {
    tris[t] = triangle(m, t);
    const V3 n = cross(sub(tris[t][1], tris[t][0]), sub(tris[t][2], tris[t][0]));
    degenerate[t] = n[0] == 0 && n[1] == 0 && n[2] == 0;
    for (size_t k = 0; k < 3; ++k) {
      lo[t][k] = std::min({tris[t][0][k], tris[t][1][k], tris[t][2][k]});
      hi[t][k] = std::max({tris[t][0][k], tris[t][1][k], tris[t][2][k]});
      glo[k] = std::min(glo[k], lo[t][k]);
      ghi[k] = std::max(ghi[k], hi[t][k]);
    }
    extent_sum += std::max({hi[t][0] - lo[t][0], hi[t][1] - lo[t][1], hi[t][2] - lo[t][2]});
  }
  // Cell size: the mean triangle extent, grown until the grid has at most 64 cells per triangle.
  double h = std::max(extent_sum / double(F), 1e-9);
  int64_t n[3];
  for (;;) {
    double cells = 1;
    for (size_t k = 0; k < 3; ++k) {
      n[k] = int64_t(std::floor((ghi[k] - glo[k]) / h)) + 1;
      cells *= double(n[k]);
    }
    if (cells <= 64.0 * double(F) + 64) break;
    h *= 2;
  }
  auto cellOf = [&](const V3& p, size_t k) {
    return std::min<int64_t>(n[k] - 1,
                             std::max<int64_t>(0, int64_t(std::floor((p[k] - glo[k]) / h))));
  };
  auto key = [&](int64_t x, int64_t y, int64_t z) { return (x * n[1] + y) * n[2] + z; };
  std::unordered_map<int64_t, std::vector<uint32_t>> grid;
  for (size_t t = 0; t < F; ++t) {
    if (degenerate[t]) continue;
    for (int64_t x = cellOf(lo[t], 0); x <= cellOf(hi[t], 0); ++x)
      for (int64_t y = cellOf(lo[t], 1); y <= cellOf(hi[t], 1); ++y)
        for (int64_t z = cellOf(lo[t], 2); z <= cellOf(hi[t], 2); ++z)
          grid[key(x, y, z)].push_back(uint32_t(t));
  }
  auto body = [&](size_t t) { return m.vertex_body ? int(m.vertex_body[m.indices[t * 3]]) : 0; };
  for (const auto& [cell, list] : grid) {
    for (size_t i = 0; i < list.size(); ++i)
      for (size_t j = i + 1; j < list.size(); ++j) {
        const uint32_t a = std::min(list[i], list[j]), b = std::max(list[i], list[j]);
        V3 corner;
        bool overlap = true;
        for (size_t k = 0; k < 3; ++k) {
          corner[k] = std::max(lo[a][k], lo[b][k]);
          overlap = overlap && corner[k] <= std::min(hi[a][k], hi[b][k]);
        }
        if (!overlap || key(cellOf(corner, 0), cellOf(corner, 1), cellOf(corner, 2)) != cell)
          continue;
        bool shared = false;
        for (int u = 0; u < 3 && !shared; ++u)
          for (int v = 0; v < 3 && !shared; ++v)
            shared = weld[m.indices[size_t(a) * 3 + size_t(u)]] ==
                     weld[m.indices[size_t(b) * 3 + size_t(v)]];
        if (shared) continue;
        double P[3][3], Q[3][3];
        for (size_t r = 0; r < 3; ++r)
          for (size_t k = 0; k < 3; ++k) {
            P[r][k] = tris[a][r][k];
            Q[r][k] = tris[b][r][k];
          }
        if (!trianglesIntersect(P, Q)) continue;
        const bool same = body(a) == body(b);
        ++out.count;
        ++(same ? out.same_body : out.cross_body);
        out.pairs.push_back({a, b, same});
      }
  }
  std::sort(out.pairs.begin(), out.pairs.end(),
            [](const auto& x, const auto& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
  if (out.pairs.size() > max_pairs) out.pairs.resize(max_pairs);
  return out;
}

double windingNumber(const AuditMesh& m, const double point[3]) {
  const Vec3d p = {point[0], point[1], point[2]};
  auto vec = [](const V3& v) { return Vec3d{v[0], v[1], v[2]}; };
  double sum = 0;
  for (size_t t = 0; t < m.triangle_count; ++t) {
    const std::array<V3, 3> tri = triangle(m, t);
    sum += solidAngle(p, vec(tri[0]), vec(tri[1]), vec(tri[2]));
  }
  return sum / (4 * 3.14159265358979323846);
}

namespace {

// Crossings of the ray p + s d (s > 0) with the mesh; -1 when one is too close to call.
// The fixed ray directions of the parity tests (none along an axis or a common mesh edge).
const V3 kRayDirs[] = {{0.5773502691896258, 0.5773502691896257, 0.5773502691896259},
                       {0.2672612419124244, -0.5345224838248488, 0.8017837257372732},
                       {-0.8164965809277261, 0.4082482904638631, 0.4082482904638630},
                       {0.1313064328597225, 0.9847982464479191, -0.1137657664785220},
                       {-0.6963106238227914, -0.1740776559556978, 0.6963106238227914}};

// Whether the ray p + s d (s > 0) crosses triangle `tri`: 1, 0, or -1 when the crossing is too
// close to call (within 1e-9 of an edge in barycentric terms, within eps_t of the origin, or
// the ray in the triangle's plane).
int rayHitsTriangle(const V3& p, const V3& d, const std::array<V3, 3>& tri, double eps_t) {
  const double eps = 1e-9;
  const V3 e1 = sub(tri[1], tri[0]), e2 = sub(tri[2], tri[0]);
  const V3 pv = cross(d, e2);
  const double det = dot(e1, pv);
  const V3 s = sub(p, tri[0]);
  if (std::fabs(det) <= 1e-12 * norm(e1) * norm(e2)) { // ray parallel to the plane
    const V3 nrm = cross(e1, e2);
    const double ln = norm(nrm);
    return ln > 0 && std::fabs(dot(s, nrm)) / ln <= eps_t ? -1 : 0; // in the plane: -1
  }
  const double u = dot(s, pv) / det;
  const V3 qv = cross(s, e1);
  const double v = dot(d, qv) / det, dist = dot(e2, qv) / det;
  if (u < -eps || v < -eps || u + v > 1 + eps || dist < -eps_t) return 0;
  if (u < eps || v < eps || u + v > 1 - eps || dist < eps_t) return -1;
  return 1;
}

// The diagonal of the mesh's bounding box (the scale of the ray tests' tolerances).
double boxDiagonal(const AuditMesh& m) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t v = 0; v < m.vertex_count; ++v)
    for (size_t k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(m.positions[v * 3 + k]));
      hi[k] = std::max(hi[k], double(m.positions[v * 3 + k]));
    }
  return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                   (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

int rayCrossings(const AuditMesh& m, const V3& p, const V3& d, double eps_t) {
  int count = 0;
  for (size_t t = 0; t < m.triangle_count; ++t) {
    const int hit = rayHitsTriangle(p, d, triangle(m, t), eps_t);
    if (hit < 0) return -1;
    count += hit;
  }
  return count;
}

} // namespace

FlippedTriangles flippedTriangles(const AuditMesh& m, size_t stride) {
  FlippedTriangles out;
  if (stride == 0) stride = 1;
  const double diag = boxDiagonal(m);
  for (size_t t = 0; t < m.triangle_count; t += stride) {
    const std::array<V3, 3> tri = triangle(m, t);
    const V3 nrm = cross(sub(tri[1], tri[0]), sub(tri[2], tri[0]));
    const double ln = norm(nrm);
    if (ln == 0) continue; // degenerate: no normal
    ++out.checked;
    const double off = 1e-4 * std::sqrt(ln);
    double q[3];
    for (size_t k = 0; k < 3; ++k)
      q[k] = (tri[0][k] + tri[1][k] + tri[2][k]) / 3 + off * nrm[k] / ln;
    const V3 p = {q[0], q[1], q[2]};
    int crossings = -1;
    for (const V3& d : kRayDirs) {
      crossings = rayCrossings(m, p, d, 1e-9 * diag);
      if (crossings >= 0) break;
    }
    const bool inside = crossings > 0 && crossings % 2 == 1;
    if (inside) out.flipped.push_back(uint32_t(t));
    if ((windingNumber(m, q) > 0.5) != inside) ++out.winding_disagrees;
  }
  return out;
}

namespace {

// One body's closed triangle soup and, per ray direction, a uniform grid over the triangles'
// projections onto the plane normal to it: a ray from p meets only the triangles binned in the
// cell of p's projection.
class BodySoup {
public:
  std::vector<std::array<V3, 3>> tris;

  int crossings(const V3& p, size_t dir, double eps_t) {
    Grid& g = grid(dir);
    const double a = dot(p, g.e1), b = dot(p, g.e2);
    const long i = cellOf(a, g.lo1, g.size1, g.n), j = cellOf(b, g.lo2, g.size2, g.n);
    if (i < 0 || j < 0) return 0;
    int count = 0;
    for (uint32_t t : g.cells[size_t(i) * g.n + size_t(j)]) {
      const int hit = rayHitsTriangle(p, kRayDirs[dir], tris[t], eps_t);
      if (hit < 0) return -1;
      count += hit;
    }
    return count;
  }

private:
  struct Grid {
    bool built = false;
    V3 e1{}, e2{};
    double lo1 = 0, lo2 = 0, size1 = 1, size2 = 1;
    size_t n = 1;
    std::vector<std::vector<uint32_t>> cells;
  };
  Grid grids[std::size(kRayDirs)];

  static long cellOf(double x, double lo, double size, size_t n) {
    const double f = (x - lo) / size;
    if (f < 0 || f >= double(n)) return -1;
    return long(f);
  }

  Grid& grid(size_t dir) {
    Grid& g = grids[dir];
    if (g.built) return g;
    g.built = true;
    const V3& d = kRayDirs[dir];
    const V3 helper = std::fabs(d[0]) < 0.9 ? V3{1, 0, 0} : V3{0, 1, 0};
    g.e1 = cross(d, helper);
    const double l1 = norm(g.e1);
    g.e1 = {g.e1[0] / l1, g.e1[1] / l1, g.e1[2] / l1};
    g.e2 = cross(d, g.e1);
    std::vector<std::array<double, 4>> box(tris.size()); // lo1, hi1, lo2, hi2
    double lo1 = 1e300, hi1 = -1e300, lo2 = 1e300, hi2 = -1e300;
    for (size_t t = 0; t < tris.size(); ++t) {
      std::array<double, 4> b = {1e300, -1e300, 1e300, -1e300};
      for (const V3& v : tris[t]) {
        const double x = dot(v, g.e1), y = dot(v, g.e2);
        b[0] = std::min(b[0], x), b[1] = std::max(b[1], x);
        b[2] = std::min(b[2], y), b[3] = std::max(b[3], y);
      }
      box[t] = b;
      lo1 = std::min(lo1, b[0]), hi1 = std::max(hi1, b[1]);
      lo2 = std::min(lo2, b[2]), hi2 = std::max(hi2, b[3]);
    }
    // Margins: a ray within the edge tolerance of a triangle still finds it (and is retried).
    const double margin = 1e-6 * (1 + std::max(hi1 - lo1, hi2 - lo2));
    g.n = std::max<size_t>(1, size_t(std::sqrt(double(tris.size()) / 2)));
    g.lo1 = lo1 - margin, g.lo2 = lo2 - margin;
    g.size1 = (hi1 - lo1 + 2 * margin) / double(g.n) * (1 + 1e-12);
    g.size2 = (hi2 - lo2 + 2 * margin) / double(g.n) * (1 + 1e-12);
    g.cells.assign(g.n * g.n, {});
    for (size_t t = 0; t < tris.size(); ++t) {
      const auto& b = box[t];
      auto clampCell = [&](double x, double lo, double size) {
        return std::min<long>(long(g.n) - 1, std::max<long>(0, long((x - lo) / size)));
      };
      const long i0 = clampCell(b[0] - margin, g.lo1, g.size1),
                 i1 = clampCell(b[1] + margin, g.lo1, g.size1);
      const long j0 = clampCell(b[2] - margin, g.lo2, g.size2),
                 j1 = clampCell(b[3] + margin, g.lo2, g.size2);
      for (long i = i0; i <= i1; ++i)
        for (long j = j0; j <= j1; ++j) g.cells[size_t(i) * g.n + size_t(j)].push_back(uint32_t(t));
    }
    return g;
  }
};

using Edge = std::pair<uint32_t, uint32_t>; // welded vertex ids, directed as a triangle runs

// The boundary of a set of triangles: welded edges exactly one triangle of the set uses (how a
// triangle is wound does not matter), directed as that triangle runs.
std::vector<Edge> boundaryEdges(const AuditMesh& m, const std::vector<uint32_t>& weld,
                                const std::vector<uint32_t>& tris) {
  std::map<Edge, std::pair<int, Edge>> uses; // undirected key -> (count, directed edge)
  for (uint32_t t : tris)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = weld[m.indices[t * 3 + k]], b = weld[m.indices[t * 3 + (k + 1) % 3]];
      if (a == b) continue;
      auto& u = uses[{std::min(a, b), std::max(a, b)}];
      ++u.first;
      u.second = {a, b};
    }
  std::vector<Edge> out;
  for (const auto& [key, u] : uses)
    if (u.first == 1) out.push_back(u.second);
  return out;
}

// The boundary as cycles of vertices, or nothing when a vertex has two outgoing edges (or a
// walk does not close).
std::vector<std::vector<uint32_t>> boundaryCycles(const std::vector<Edge>& edges) {
  std::map<uint32_t, uint32_t> next;
  for (const Edge& e : edges)
    if (!next.emplace(e.first, e.second).second) return {};
  std::vector<std::vector<uint32_t>> cycles;
  std::map<uint32_t, bool> used;
  for (const auto& [start, unused] : next) {
    (void)unused;
    if (used[start]) continue;
    std::vector<uint32_t> cycle;
    uint32_t v = start;
    while (!used[v]) {
      used[v] = true;
      cycle.push_back(v);
      const auto it = next.find(v);
      if (it == next.end()) return {};
      v = it->second;
    }
    if (v != start) return {};
    cycles.push_back(std::move(cycle));
  }
  return cycles;
}

} // namespace

BodyFlips flippedTrianglesPerBody(const AuditMesh& m, size_t stride) {
  BodyFlips out;
  if (stride == 0) stride = 1;
  if (!m.vertex_body) return out;
  const std::vector<uint32_t> weld = weldIds(m);
  std::map<int, std::vector<uint32_t>> body_tris;
  for (size_t t = 0; t < m.triangle_count; ++t)
    body_tris[m.vertex_body[m.indices[t * 3]]].push_back(uint32_t(t));
  struct Body {
    std::vector<uint32_t> tris;
    std::vector<Edge> boundary;
    std::vector<std::vector<uint32_t>> cycles; // empty when pinched or already closed
    bool pinched = false;
  };
  std::map<int, Body> bodies;
  for (auto& [id, tris] : body_tris) {
    Body b;
    b.tris = tris;
    b.boundary = boundaryEdges(m, weld, tris);
    b.cycles = boundaryCycles(b.boundary);
    b.pinched = !b.boundary.empty() && b.cycles.empty();
    bodies[id] = std::move(b);
  }
  const double diag = boxDiagonal(m);
  // A fan over a cycle, winding against the cycle's direction (reversed: with it).
  auto fan = [&](BodySoup& soup, const std::vector<uint32_t>& cycle, bool with) {
    V3 c = {0, 0, 0};
    for (uint32_t v : cycle) {
      const V3 p = vertex(m, v);
      for (int k = 0; k < 3; ++k) c[k] += p[k] / double(cycle.size());
    }
    for (size_t i = 0; i < cycle.size(); ++i) {
      const V3 a = vertex(m, cycle[i]), b = vertex(m, cycle[(i + 1) % cycle.size()]);
      soup.tris.push_back(with ? std::array<V3, 3>{a, b, c} : std::array<V3, 3>{b, a, c});
    }
  };
  for (auto& [id, body] : bodies) {
    ++out.bodies;
    BodySoup soup;
    for (uint32_t t : body.tris) soup.tris.push_back(triangle(m, t));
    if (!body.pinched) {
      for (const auto& cycle : body.cycles) fan(soup, cycle, false);
    } else {
      // Capped with the other bodies' cycles along this boundary (reversed: their fans close
      // this body from the other side of the same ring).
      std::map<Edge, int> open;
      for (const Edge& e : body.boundary) ++open[e];
      for (const auto& [other_id, other] : bodies) {
        if (other_id == id) continue;
        for (const auto& cycle : other.cycles) {
          bool along = true;
          for (size_t i = 0; i < cycle.size() && along; ++i) {
            const auto it = open.find({cycle[(i + 1) % cycle.size()], cycle[i]});
            along = it != open.end() && it->second > 0;
          }
          if (!along) continue;
          for (size_t i = 0; i < cycle.size(); ++i)
            --open[{cycle[(i + 1) % cycle.size()], cycle[i]}];
          fan(soup, cycle, true);
        }
      }
      for (const auto& [e, n] : open)
        if (n != 0) {
          ++out.unclosed;
          break;
        }
    }
    for (size_t k = 0; k < body.tris.size(); k += 1) {
      const uint32_t t = body.tris[k];
      if (t % stride != 0) continue;
      const std::array<V3, 3> tri = triangle(m, t);
      const V3 nrm = cross(sub(tri[1], tri[0]), sub(tri[2], tri[0]));
      const double ln = norm(nrm);
      if (ln == 0) continue;
      ++out.checked;
      const double off = 1e-4 * std::sqrt(ln);
      V3 p;
      for (size_t i = 0; i < 3; ++i)
        p[i] = (tri[0][i] + tri[1][i] + tri[2][i]) / 3 + off * nrm[i] / ln;
      int crossings = -1;
      for (size_t d = 0; d < std::size(kRayDirs) && crossings < 0; ++d)
        crossings = soup.crossings(p, d, 1e-9 * diag);
      if (crossings > 0 && crossings % 2 == 1) out.flipped.push_back(t);
    }
  }
  std::sort(out.flipped.begin(), out.flipped.end());
  return out;
}

double enclosedVolume(const AuditMesh& m) {
  double sum = 0;
  for (size_t t = 0; t < m.triangle_count; ++t) {
    const std::array<V3, 3> tri = triangle(m, t);
    sum += dot(tri[0], cross(tri[1], tri[2]));
  }
  return sum / 6;
}

SharpEdges sharpEdges(const AuditMesh& m, double angle_rad) {
  SharpEdges out;
  const std::vector<uint32_t> weld = weldIds(m);
  std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> edges;
  for (size_t t = 0; t < m.triangle_count; ++t)
    for (size_t e = 0; e < 3; ++e) {
      const uint32_t a = weld[m.indices[t * 3 + e]], b = weld[m.indices[t * 3 + (e + 1) % 3]];
      if (a == b) continue;
      edges[{std::min(a, b), std::max(a, b)}].push_back(uint32_t(t));
    }
  out.edge_count = edges.size();
  for (const auto& [edge, faces] : edges) {
    if (faces.size() != 2) {
      ++out.open_or_nonmanifold;
      continue;
    }
    const std::array<V3, 3> t0 = triangle(m, faces[0]), t1 = triangle(m, faces[1]);
    const V3 n0 = cross(sub(t0[1], t0[0]), sub(t0[2], t0[0]));
    const V3 n1 = cross(sub(t1[1], t1[0]), sub(t1[2], t1[0]));
    const double angle = std::atan2(norm(cross(n0, n1)), dot(n0, n1));
    if (angle > angle_rad) out.edges.push_back({edge.first, edge.second, angle});
  }
  return out;
}

} // namespace hs
