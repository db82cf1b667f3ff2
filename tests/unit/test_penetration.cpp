// Interpenetration (host/render/penetration.h): the fast measure against a brute-force
// reference of the same definition written here (every vertex against every triangle, its own
// welding, loops and fans), closed-form cases on synthetic boxes, and the hand (the palm sheet
// of `default` and the tube palm of `tubes`): with the sheet nothing is inside anything at rest,
// and a fingertip pushed into the palm is as deep as the palm's surface says.
#include "host/eval/posed_mesh.h"
#include "host/job/pipeline.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/pose_io.h"
#include "host/poses/random_poses.h"
#include "host/render/keypoints.h"
#include "host/render/penetration.h"
#include "tests/hand_geometry_support.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numeric>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace {

using hs_test::D3;
using hs_test::pointTriangleDistance;
using hs_test::solidAngle;

constexpr double kPi = 3.14159265358979323846;

// ---- The reference: the definition of penetration.h, brute force -----------------------------

D3 at(const std::vector<float>& pos, uint32_t v) {
  return {pos[size_t(v) * 3], pos[size_t(v) * 3 + 1], pos[size_t(v) * 3 + 2]};
}

// A triangle soup whose vertices each belong to one part.
struct Soup {
  std::vector<float> positions; // 3 per vertex
  std::vector<uint32_t> indices;
  std::vector<uint8_t> vertex_part;
  int parts = 0;
  std::vector<int> part_body; // empty: each part its own body
  int bodyOf(int part) const { return part_body.empty() ? part : part_body[size_t(part)]; }
};

// One part's closed surface for the reference: its triangles and its fans (centroid, v, u).
struct RefPart {
  std::vector<std::array<D3, 3>> own, fans;
  std::set<int> welded; // weld ids of the part's vertices
};

struct RefModel {
  std::vector<int> weld;                                           // per vertex
  std::vector<std::vector<uint32_t>> triangles;                    // per part, 3 per triangle
  std::vector<std::vector<std::vector<std::array<int, 2>>>> loops; // per part: loops of edges
};

int findRoot(std::map<int, int>& parent, int x) {
  while (parent[x] != x) x = parent[x];
  return x;
}

// How boundary edges are grouped into loops: the definition's simple loops, or (to show what
// the definition changes) one loop per connected set of boundary edges.
enum class Loops { kSimple, kConnected };

// The simple closed loops of a set of directed boundary edges (weld ids at `weld`): walk from
// an edge along unused edges until the walk returns to a vertex it has visited; the loop from
// there on is one loop (removed), the walk's edges before it go back. Closed surfaces only.
std::vector<std::vector<std::array<int, 2>>> simpleLoops(std::vector<std::array<int, 2>> edges,
                                                         const std::vector<int>& weld) {
  std::vector<std::vector<std::array<int, 2>>> loops;
  while (!edges.empty()) {
    std::vector<size_t> walk = {edges.size() - 1};
    std::vector<int> visited = {weld[size_t(edges.back()[0])]};
    while (true) {
      const int w = weld[size_t(edges[walk.back()][1])];
      const auto seen = std::find(visited.begin(), visited.end(), w);
      if (seen != visited.end()) {
        std::vector<size_t> cycle(walk.begin() + (seen - visited.begin()), walk.end());
        std::vector<std::array<int, 2>> loop;
        for (size_t e : cycle) loop.push_back(edges[e]);
        std::sort(cycle.rbegin(), cycle.rend());
        for (size_t e : cycle) edges.erase(edges.begin() + std::ptrdiff_t(e));
        loops.push_back(loop);
        break;
      }
      visited.push_back(w);
      size_t next = edges.size();
      for (size_t e = edges.size(); e-- > 0;)
        if (weld[size_t(edges[e][0])] == w &&
            std::find(walk.begin(), walk.end(), e) == walk.end()) {
          next = e;
          break;
        }
      if (next == edges.size()) { // not closed: the rest as one loop
        loops.push_back(edges);
        edges.clear();
        break;
      }
      walk.push_back(next);
    }
  }
  return loops;
}

// Welding, boundary edges and their loops, from one pose (the reference's own code).
RefModel refModel(const Soup& soup, Loops grouping = Loops::kSimple) {
  RefModel m;
  std::map<std::array<float, 3>, int> ids;
  const size_t n = soup.vertex_part.size();
  for (size_t v = 0; v < n; ++v) {
    std::array<float, 3> key = {soup.positions[v * 3], soup.positions[v * 3 + 1],
                                soup.positions[v * 3 + 2]};
    m.weld.push_back(ids.emplace(key, int(ids.size())).first->second);
  }
  m.triangles.resize(size_t(soup.parts));
  for (size_t t = 0; t < soup.indices.size(); t += 3)
    for (int k = 0; k < 3; ++k)
      m.triangles[soup.vertex_part[soup.indices[t]]].push_back(soup.indices[t + size_t(k)]);
  m.loops.resize(size_t(soup.parts));
  for (int b = 0; b < soup.parts; ++b) {
    std::map<std::pair<int, int>, std::vector<std::array<int, 2>>> edges; // undirected -> (u, v)
    const auto& tris = m.triangles[size_t(b)];
    for (size_t t = 0; t < tris.size(); t += 3)
      for (int k = 0; k < 3; ++k) {
        const int u = int(tris[t + size_t(k)]), v = int(tris[t + size_t(k + 1) % 3]);
        const int wu = m.weld[size_t(u)], wv = m.weld[size_t(v)];
        if (wu != wv) edges[{std::min(wu, wv), std::max(wu, wv)}].push_back({u, v});
      }
    std::map<int, int> parent;
    std::vector<std::array<int, 2>> boundary;
    for (const auto& [key, uses] : edges)
      if (uses.size() == 1) {
        boundary.push_back(uses[0]);
        parent.emplace(key.first, key.first);
        parent.emplace(key.second, key.second);
        parent[findRoot(parent, key.first)] = findRoot(parent, key.second);
      }
    std::map<int, std::vector<std::array<int, 2>>> by_root;
    for (const auto& e : boundary) by_root[findRoot(parent, m.weld[size_t(e[0])])].push_back(e);
    for (const auto& [root, connected] : by_root) {
      if (grouping == Loops::kConnected) {
        m.loops[size_t(b)].push_back(connected);
        continue;
      }
      for (const auto& loop : simpleLoops(connected, m.weld)) m.loops[size_t(b)].push_back(loop);
    }
  }
  return m;
}

RefPart refPart(const RefModel& m, int b, const std::vector<float>& pos) {
  RefPart part;
  const auto& tris = m.triangles[size_t(b)];
  for (size_t t = 0; t < tris.size(); t += 3) {
    part.own.push_back({at(pos, tris[t]), at(pos, tris[t + 1]), at(pos, tris[t + 2])});
    for (int k = 0; k < 3; ++k) part.welded.insert(m.weld[tris[t + size_t(k)]]);
  }
  for (const auto& loop : m.loops[size_t(b)]) {
    std::map<int, D3> distinct; // weld id -> position
    for (const auto& e : loop)
      for (int v : e) distinct[m.weld[size_t(v)]] = at(pos, uint32_t(v));
    D3 centroid;
    for (const auto& [id, p] : distinct) centroid = centroid + p;
    centroid = (1.0 / double(distinct.size())) * centroid;
    for (const auto& e : loop)
      part.fans.push_back({centroid, at(pos, uint32_t(e[1])), at(pos, uint32_t(e[0]))});
  }
  return part;
}

hs::Penetration referencePenetration(const Soup& soup, const RefModel& m,
                                     const std::vector<float>& pos) {
  std::vector<RefPart> parts;
  for (int b = 0; b < soup.parts; ++b) parts.push_back(refPart(m, b, pos));
  hs::Penetration best;
  for (int a = 0; a < soup.parts; ++a)
    for (int b = 0; b < soup.parts; ++b) {
      if (a == b || parts[size_t(b)].own.empty()) continue;
      const RefPart& outer = parts[size_t(b)];
      std::set<uint32_t> vertices(m.triangles[size_t(a)].begin(), m.triangles[size_t(a)].end());
      for (uint32_t v : vertices) {
        if (outer.welded.count(m.weld[v])) continue; // on B's surface
        const D3 p = at(pos, v);
        double omega = 0;
        for (const auto& t : outer.own) omega += solidAngle(p, t[0], t[1], t[2]);
        for (const auto& t : outer.fans) omega += solidAngle(p, t[0], t[1], t[2]);
        if (omega / (4 * kPi) <= 0.5) continue;
        double depth = 1e300;
        for (const auto& t : outer.own)
          depth = std::min(depth, pointTriangleDistance(p, t[0], t[1], t[2]));
        if (depth > best.depth_mm) best = {depth, soup.bodyOf(a), soup.bodyOf(b), a, b, int64_t(v)};
      }
    }
  return best;
}

// The hand's parts: hs::penetrationPart of each patch (the definition's grouping).
Soup handSoup(const hs::Topology& topo, const std::vector<float>& rest_positions) {
  Soup s;
  s.positions = rest_positions;
  s.indices = topo.indices;
  const size_t per_patch = size_t(topo.grid) * size_t(topo.grid);
  s.parts = int(hs::partNames().size());
  s.part_body.assign(size_t(s.parts), -1);
  for (size_t v = 0; v < topo.vertex_count; ++v) {
    const hs::PatchInfo& patch = topo.patches[v / per_patch];
    s.vertex_part.push_back(uint8_t(hs::penetrationPart(patch)));
    s.part_body[size_t(hs::penetrationPart(patch))] = patch.body;
  }
  return s;
}

std::vector<float> positionsOf(const hs::HandProfile& prof, const hs::Topology& topo,
                               const float* pose) {
  return hs::posedMesh(prof, topo, pose).positions;
}

std::string describe(const hs::Penetration& p) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.4f mm (%s in %s; %s in %s)", p.depth_mm,
                p.inner < 0 ? "-" : hs::penetrationBodyName(p.inner).c_str(),
                p.outer < 0 ? "-" : hs::penetrationBodyName(p.outer).c_str(),
                p.inner_part < 0 ? "-" : hs::penetrationPartName(p.inner_part).c_str(),
                p.outer_part < 0 ? "-" : hs::penetrationPartName(p.outer_part).c_str());
  return buf;
}

// ---- Synthetic boxes -------------------------------------------------------------------------

// An axis-aligned box [lo, hi] as six faces of n x n quads each, every face its own vertices
// (shared edges bit-identical, not welded, as the hand's patches), counter-clockwise from
// outside. `skip` names a face to leave out (0..5: -x, +x, -y, +y, -z, +z), -1 none;
// `flip` one to turn inside out.
void addBox(Soup& s, std::array<float, 3> lo, std::array<float, 3> hi, int n, int body,
            int skip = -1, int flip = -1) {
  s.parts = std::max(s.parts, body + 1);
  for (int face = 0; face < 6; ++face) {
    if (face == skip) continue;
    const int axis = face / 2, u_axis = (axis + 1) % 3, v_axis = (axis + 2) % 3;
    const bool positive = face % 2 == 1;
    const uint32_t base = uint32_t(s.vertex_part.size());
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j) {
        std::array<float, 3> p;
        p[size_t(axis)] = positive ? hi[size_t(axis)] : lo[size_t(axis)];
        // Grid coordinates as lo + (hi - lo) * i / n, the same expression on every face.
        p[size_t(u_axis)] =
            lo[size_t(u_axis)] + (hi[size_t(u_axis)] - lo[size_t(u_axis)]) * float(i) / float(n);
        p[size_t(v_axis)] =
            lo[size_t(v_axis)] + (hi[size_t(v_axis)] - lo[size_t(v_axis)]) * float(j) / float(n);
        s.positions.insert(s.positions.end(), p.begin(), p.end());
        s.vertex_part.push_back(uint8_t(body));
      }
    auto vid = [&](int i, int j) { return base + uint32_t(i * (n + 1) + j); };
    // u x v = +axis: counter-clockwise about +axis for (i, j) increasing u then v.
    const bool ccw = positive != (face == flip);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        uint32_t a = vid(i, j), b = vid(i + 1, j), c = vid(i + 1, j + 1), d = vid(i, j + 1);
        if (ccw)
          s.indices.insert(s.indices.end(), {a, b, c, a, c, d});
        else
          s.indices.insert(s.indices.end(), {a, c, b, a, d, c});
      }
  }
}

hs::Penetration fastOf(const Soup& s) {
  const hs::PenetrationModel model =
      hs::makePenetrationModel(s.positions.data(), s.vertex_part.size(), s.indices.data(),
                               s.indices.size() / 3, s.vertex_part.data(), s.parts);
  return hs::measurePenetration(model, s.positions.data());
}

hs::Penetration referenceOf(const Soup& s) {
  return referencePenetration(s, refModel(s), s.positions);
}

TEST(Penetration, BoxPushedIntoABoxFace) {
  // A = [8, 12] x [4, 6]^2 through B = [0, 10]^3's face x = 10: A's face x = 8 is 2 mm inside
  // B; B's vertex (10, 5, 5) is 1 mm inside A (1 mm from A's faces y, z = 4, 6).
  Soup s;
  addBox(s, {0, 0, 0}, {10, 10, 10}, 4, 1);
  addBox(s, {8, 4, 4}, {12, 6, 6}, 4, 0);
  const hs::Penetration p = fastOf(s);
  EXPECT_NEAR(p.depth_mm, 2.0, 1e-6);
  EXPECT_EQ(p.inner, 0);
  EXPECT_EQ(p.outer, 1);
  const hs::Penetration ref = referenceOf(s);
  EXPECT_NEAR(ref.depth_mm, 2.0, 1e-6);
  EXPECT_EQ(ref.inner, 0);
}

TEST(Penetration, SeparateAndTouchingBoxesDoNotPenetrate) {
  Soup apart;
  addBox(apart, {0, 0, 0}, {10, 10, 10}, 2, 0);
  addBox(apart, {11, 0, 0}, {20, 10, 10}, 2, 1);
  EXPECT_EQ(fastOf(apart).depth_mm, 0.0);
  EXPECT_EQ(fastOf(apart).inner, -1);
  // Sharing the face x = 10 (bit-identical vertices): those vertices are on the other's surface.
  Soup touching;
  addBox(touching, {0, 0, 0}, {10, 10, 10}, 2, 0);
  addBox(touching, {10, 0, 0}, {20, 10, 10}, 2, 1);
  EXPECT_EQ(fastOf(touching).depth_mm, 0.0);
  EXPECT_EQ(referenceOf(touching).depth_mm, 0.0);
}

TEST(Penetration, OpenBodyIsClosedByAFanButDepthIsToItsOwnTriangles) {
  // B = [0, 10]^3 without its top face z = 10 (a cup; the fan closes it at z = 10). A =
  // [4, 6]^2 x [7, 12] dips 3 mm below the rim: its bottom face's centre vertex (5, 5, 7) is
  // inside the closed cup, 5 mm from its walls (the nearest of B's own triangles; the fan, 3 mm
  // away, is not B's surface).
  Soup s;
  addBox(s, {0, 0, 0}, {10, 10, 10}, 5, 1, /*skip=*/5);
  addBox(s, {4, 4, 7}, {6, 6, 12}, 2, 0);
  const hs::PenetrationModel model =
      hs::makePenetrationModel(s.positions.data(), s.vertex_part.size(), s.indices.data(),
                               s.indices.size() / 3, s.vertex_part.data(), s.parts);
  ASSERT_EQ(model.parts[1].loop_edge_begin.size(), 2u); // one loop
  EXPECT_EQ(model.parts[1].loop_edge_begin[1], 20u);    // the rim: 4 sides x 5 edges
  EXPECT_TRUE(model.parts[1].closed);
  const hs::Penetration p = hs::measurePenetration(model, s.positions.data());
  EXPECT_NEAR(p.depth_mm, 5.0, 1e-6);
  EXPECT_EQ(p.inner, 0);
  EXPECT_EQ(p.outer, 1);
  EXPECT_NEAR(referenceOf(s).depth_mm, 5.0, 1e-6);
}

TEST(Penetration, OverlappingPartsOfOneBodyCountAsInside) {
  // B: two overlapping closed boxes (as today's palm tubes; winding number 2 where they
  // overlap). A = [3, 7] x [4, 6]^2 lies in the overlap [2, 8] x [2, 8]^2; its corners are 1 mm
  // from B's nearest triangles, the faces x = 2 and x = 8 that each box has inside the other
  // (the union's outer surface would be 2 mm away).
  Soup s;
  addBox(s, {-10, 2, 2}, {8, 8, 8}, 3, 1);
  addBox(s, {2, 2, 2}, {20, 8, 8}, 3, 1);
  addBox(s, {3, 4, 4}, {7, 6, 6}, 1, 0);
  const hs::Penetration p = fastOf(s);
  EXPECT_NEAR(p.depth_mm, 1.0, 1e-6);
  EXPECT_EQ(p.inner, 0);
  EXPECT_NEAR(referenceOf(s).depth_mm, 1.0, 1e-6);
}

TEST(Penetration, GrazingRaysAndNonClosedBodiesMatchTheReference) {
  // Vertices of A on B's grid lines (rays through B's edges and vertices: the crossing count
  // falls back to solid angles), and a body with one face inside out (not a closed surface:
  // solid angles only).
  Soup grazing;
  addBox(grazing, {0, 0, 0}, {10, 10, 10}, 4, 1);
  addBox(grazing, {5, 2.5f, 2.5f}, {12.5f, 7.5f, 7.5f}, 2, 0);
  const hs::Penetration g = fastOf(grazing), g_ref = referenceOf(grazing);
  EXPECT_NEAR(g.depth_mm, 5.0, 1e-6); // (5, 5, 5): its ray meets B at B's vertex (10, 5, 5)
  EXPECT_NEAR(g.depth_mm, g_ref.depth_mm, 1e-9);
  EXPECT_EQ(g.inner, g_ref.inner);

  Soup flipped;
  addBox(flipped, {0, 0, 0}, {10, 10, 10}, 3, 1, -1, /*flip=*/3);
  addBox(flipped, {6, 3, 3}, {14, 6, 6}, 2, 0);
  const hs::PenetrationModel model = hs::makePenetrationModel(
      flipped.positions.data(), flipped.vertex_part.size(), flipped.indices.data(),
      flipped.indices.size() / 3, flipped.vertex_part.data(), flipped.parts);
  EXPECT_FALSE(model.parts[1].closed);
  const hs::Penetration f = hs::measurePenetration(model, flipped.positions.data());
  const hs::Penetration f_ref = referenceOf(flipped);
  EXPECT_NEAR(f.depth_mm, f_ref.depth_mm, 1e-9);
  EXPECT_EQ(f.inner, f_ref.inner);
  EXPECT_EQ(f.outer, f_ref.outer);
}

// ---- The hand --------------------------------------------------------------------------------

const hs::HandProfile& profileNamed(const std::string& name) {
  static std::map<std::string, hs::HandProfile> loaded;
  auto it = loaded.find(name);
  if (it == loaded.end()) it = loaded.emplace(name, hs::loadProfile(name)).first;
  return it->second;
}

// One profile's hand at tessellation `tess`: the fast model and the reference's.
struct HandCase {
  const hs::HandProfile& prof;
  hs::Topology topo;
  std::vector<float> rest;
  hs::PenetrationModel model;
  Soup soup;
  RefModel ref;

  HandCase(int tess, const std::string& profile)
      : prof(profileNamed(profile)), topo(hs::buildTopology(tess, prof.rig)) {
    rest = positionsOf(prof, topo, prof.rest.data());
    model = hs::makePenetrationModel(topo, rest.data());
    soup = handSoup(topo, rest);
    ref = refModel(soup);
  }
  hs::Penetration fast(const float* pose) const {
    const std::vector<float> pos = positionsOf(prof, topo, pose);
    return hs::measurePenetration(model, pos.data());
  }
  hs::Penetration reference(const float* pose) const {
    return referencePenetration(soup, ref, positionsOf(prof, topo, pose));
  }
};

const hs::PoseBatch& gestures(const std::string& profile) {
  static std::map<std::string, hs::PoseBatch> read;
  auto it = read.find(profile);
  if (it == read.end())
    it = read.emplace(profile,
                      hs::readPoses(hs_test::dataFile("gestures.csv"), profileNamed(profile)))
             .first;
  return it->second;
}

void expectSame(const hs::Penetration& fast, const hs::Penetration& ref, const std::string& what) {
  EXPECT_NEAR(fast.depth_mm, ref.depth_mm, 1e-4) << what;
  if (ref.depth_mm > 1e-4) {
    EXPECT_EQ(fast.inner, ref.inner) << what << ": " << describe(fast) << " vs " << describe(ref);
    EXPECT_EQ(fast.outer, ref.outer) << what << ": " << describe(fast) << " vs " << describe(ref);
    EXPECT_EQ(fast.inner_part, ref.inner_part) << what << ": " << describe(fast);
    EXPECT_EQ(fast.outer_part, ref.outer_part) << what << ": " << describe(fast);
  }
}

// The profiles of the hand tests: the palm sheet (`default`) and the tube palm (`tubes`).
const char* const kHandProfiles[] = {"default", "tubes"};

int partId(const std::string& name) {
  const auto& names = hs::partNames();
  return int(std::find(names.begin(), names.end(), name) - names.begin());
}
int palmPart() {
  return partId("palm");
}

// Each part is closed by its loops, each loop simple (no welded vertex twice): a movable bone
// is open at its two joint rings (the distal bone at one), the palm sheet at its four knuckle
// rings (which share their web points) and the lens where the collar meets it, the collar at
// the lens and the thumb's MCP ring; the tube palm at its five tubes' ends.
TEST(Penetration, HandPartsAreClosedBySimpleLoops) {
  for (const char* profile : kHandProfiles) {
    const HandCase hand(hs::kDefaultTess, profile);
    const bool sheet = std::string(profile) == "default";
    std::vector<int> weld(hand.topo.vertex_count);
    {
      std::map<std::array<float, 3>, int> ids;
      for (size_t v = 0; v < weld.size(); ++v)
        weld[v] = ids.emplace(std::array<float, 3>{hand.rest[v * 3], hand.rest[v * 3 + 1],
                                                   hand.rest[v * 3 + 2]},
                              int(ids.size()))
                      .first->second;
    }
    for (size_t q = 0; q < hand.model.parts.size(); ++q) {
      const hs::PenetrationPart& part = hand.model.parts[q];
      const std::string name = hs::partNames()[q];
      const std::string what = std::string(profile) + " " + name;
      if (part.triangles.empty()) {
        // Unused ids: background, the regions merged into palm and collar; the tube palm's
        // thumb metacarpal is the thumb's bone.
        EXPECT_TRUE(name == "background" || name == "forearm" || name == "thenar" ||
                    name == "hypothenar")
            << what;
        continue;
      }
      EXPECT_TRUE(part.closed) << what;
      const size_t loops = part.loop_edge_begin.size() - 1;
      size_t expected = 2;
      if (name.find("_distal") != std::string::npos) expected = 1;
      if (name == "palm") expected = sheet ? 5 : 5; // knuckle rings + lens; tubes: 5 tube ends
      EXPECT_EQ(loops, expected) << what;
      for (size_t l = 0; l < loops; ++l) {
        std::set<int> seen;
        for (uint32_t e = part.loop_edge_begin[l]; e < part.loop_edge_begin[l + 1]; ++e) {
          const uint32_t from = part.loop_edges[size_t(e) * 2];
          EXPECT_TRUE(seen.insert(weld[from]).second) << what << " loop " << l;
        }
        EXPECT_EQ(seen.size(), part.loop_vertex_begin[l + 1] - part.loop_vertex_begin[l]) << what;
      }
    }
  }
}

TEST(Penetration, FastEqualsBruteForceOnGesturesAndRandomPoses) {
  // Tessellation 4 keeps the brute force affordable; every third gesture also at the default 8.
  for (const char* profile : kHandProfiles) {
    const HandCase coarse(4, profile);
    const size_t kRandom = 24;
    const std::vector<float> random = hs::randomPoses(coarse.prof, 2024, kRandom);
    for (size_t i = 0; i < kRandom; ++i) {
      const float* pose = &random[i * hs::kNumDofs];
      expectSame(coarse.fast(pose), coarse.reference(pose),
                 std::string(profile) + " random pose " + std::to_string(i));
    }
    const HandCase fine(hs::kDefaultTess, profile);
    const hs::PoseBatch& g = gestures(profile);
    std::printf("  %s, T = %d:\n", profile, hs::kDefaultTess);
    for (size_t i = 0; i < g.count; ++i) {
      const std::string what = std::string(profile) + " gesture " + g.ids[i];
      expectSame(coarse.fast(g.pose(i)), coarse.reference(g.pose(i)), what);
      const hs::Penetration f = fine.fast(g.pose(i));
      if (i % 3 == 1) expectSame(f, fine.reference(g.pose(i)), what + " (T = 8)");
      std::printf("    %-10s %s\n", g.ids[i].c_str(), describe(f).c_str());
    }
  }
}

TEST(Penetration, ConcurrentCallsGiveTheSameAnswer) {
  const HandCase hand(hs::kDefaultTess, "default");
  const std::vector<float> poses = hs::randomPoses(hand.prof, 99, 8);
  std::vector<std::vector<float>> meshes;
  for (size_t i = 0; i < 8; ++i)
    meshes.push_back(positionsOf(hand.prof, hand.topo, &poses[i * hs::kNumDofs]));
  std::vector<hs::Penetration> serial, parallel(8);
  for (const auto& m : meshes) serial.push_back(hs::measurePenetration(hand.model, m.data()));
  std::vector<std::thread> threads;
  for (size_t i = 0; i < 8; ++i)
    threads.emplace_back(
        [&, i] { parallel[i] = hs::measurePenetration(hand.model, meshes[i].data()); });
  for (auto& t : threads) t.join();
  for (size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(serial[i].depth_mm, parallel[i].depth_mm) << i;
    EXPECT_EQ(serial[i].inner, parallel[i].inner) << i;
  }
}

// The palm sheet (`default`): at rest and in the open gestures no body reaches into another
// (the tube palm of `tubes` does not have this property: there the index metacarpal tube lies
// 9.9 mm inside the thumb's movable part at rest). The brute force says the same.
TEST(Penetration, RestAndOpenHandsDoNotPenetrate) {
  const HandCase hand(hs::kDefaultTess, "default");
  const hs::Penetration rest = hand.fast(hand.prof.rest.data());
  EXPECT_LT(rest.depth_mm, 0.5) << describe(rest);
  EXPECT_LT(hand.reference(hand.prof.rest.data()).depth_mm, 0.5);
  const hs::PoseBatch& g = gestures("default");
  int seen = 0;
  for (size_t i = 0; i < g.count; ++i)
    if (g.ids[i] == "open" || g.ids[i] == "spread") {
      const hs::Penetration p = hand.fast(g.pose(i));
      EXPECT_LT(p.depth_mm, 0.5) << g.ids[i] << ": " << describe(p);
      ++seen;
    }
  EXPECT_EQ(seen, 2);
}

// The palm sheet (`default`): the thumb fully flexed and abducted buries its tip in the palm.
TEST(Penetration, ThumbTipPushedIntoThePalmIsAsDeepAsThePalmSurfaceSays) {
  // Pose from the DOFs: the rest pose with the thumb's four DOFs at their upper limits.
  // Independent estimate: the thumb tip keypoint (the apex of the tip cap, on the skin) checked
  // inside the palm's surface by the brute-force winding number, its depth the distance to the
  // palm's triangles. The measure, a maximum over every vertex, is at least that, of the same
  // order, found on the thumb near its tip, and equal to the brute force.
  const HandCase hand(hs::kDefaultTess, "default");
  std::vector<float> pose(hand.prof.rest.begin(), hand.prof.rest.end());
  for (const char* dof : {"thumb_cmc_flex", "thumb_cmc_abd", "thumb_mcp_flex", "thumb_ip_flex"})
    pose[size_t(hs::findDof(dof))] = hand.prof.limits[size_t(hs::findDof(dof))].hi;
  const hs::PosedBatch posed = hs::posedMesh(hand.prof, hand.topo, pose.data());
  HsSkeleton sk;
  hs_skeleton(&hand.prof.rig, posed.dofsOf(0), &sk);
  float keypoints[hs::kJointFloatsPerPose];
  hs::handKeypoints(keypoints, hand.prof.rig, sk);
  const int kThumbTip = 4;
  const D3 tip = {keypoints[kThumbTip * 3], keypoints[kThumbTip * 3 + 1],
                  keypoints[kThumbTip * 3 + 2]};
  const RefPart palm = refPart(hand.ref, palmPart(), posed.positions);
  double omega = 0, tip_depth = 1e300;
  for (const auto& t : palm.own) {
    omega += solidAngle(tip, t[0], t[1], t[2]);
    tip_depth = std::min(tip_depth, pointTriangleDistance(tip, t[0], t[1], t[2]));
  }
  for (const auto& t : palm.fans) omega += solidAngle(tip, t[0], t[1], t[2]);
  ASSERT_GT(omega / (4 * kPi), 0.5) << "the thumb tip is not inside the palm";
  const hs::Penetration p = hs::measurePenetration(hand.model, posed.positions.data());
  ASSERT_GE(p.vertex, 0);
  const double from_tip = dist(at(posed.positions, uint32_t(p.vertex)), tip);
  std::printf("  thumb tip %.2f mm under the palm's surface; penetration %s, its vertex %.2f mm "
              "from the tip\n",
              tip_depth, describe(p).c_str(), from_tip);
  EXPECT_GT(tip_depth, 2.0);
  EXPECT_GE(p.depth_mm, tip_depth - 0.05); // the tip apex is a vertex (to float rounding)
  // The distance to the palm's triangles moves no faster than the point: at most the tip's
  // depth plus the deepest vertex's distance from the tip.
  EXPECT_LE(p.depth_mm, tip_depth + from_tip + 1e-6);
  EXPECT_EQ(p.inner, 0);
  EXPECT_EQ(p.outer, hs::kPalmBody);
  EXPECT_LT(from_tip, 5.0); // measured 1.8 mm
  expectSame(p, referencePenetration(hand.soup, hand.ref, posed.positions), "thumb in the palm");
}

} // namespace

namespace {

// The bundled gestures (data/gestures.csv, retuned for the palm sheet; under 1 mm):
// no finger inside another finger or the palm, by the fast measure and by the brute-force
// reference.
TEST(Penetration, BundledGesturesStayUnderOneMillimetre) {
  const HandCase hand(hs::kDefaultTess, "default");
  const hs::PoseBatch& g = gestures("default");
  ASSERT_EQ(g.count, 13u);
  for (size_t i = 0; i < g.count; ++i) {
    const hs::Penetration fast = hand.fast(g.pose(i)), ref = hand.reference(g.pose(i));
    EXPECT_LT(fast.depth_mm, 1.0) << g.ids[i] << ": " << describe(fast);
    expectSame(fast, ref, g.ids[i]);
  }
}

} // namespace

namespace {

// The rest pose with some DOFs (file units: degrees) set.
std::vector<float> restWith(const hs::HandProfile& prof,
                            const std::vector<std::pair<const char*, float>>& dofs) {
  std::vector<float> pose(prof.rest.begin(), prof.rest.end());
  for (const auto& [name, value] : dofs) pose[size_t(hs::findDof(name))] = value;
  return pose;
}

// Probe poses (the palm sheet, `default`), each measured by the fast measure and the brute force
// at T = 8 and by the runs' measure (T = 16).
struct Probe {
  const char* what;
  std::vector<std::pair<const char*, float>> dofs;
};
const std::vector<Probe>& probes() {
  static const std::vector<Probe> p = {
      {"rest", {}},
      {"little folded",
       {{"little_mcp_flex", 0}, {"little_pip_flex", 110}, {"little_dip_flex", 90}}},
      // Flexed fully without abduction, the thumb presses its collar into the palm (the
      // sampler rejects this pose; the default hand's rigid collar row 1 keeps the collar out
      // of the palm in the poses it accepts).
      {"thumb collar through the palm", {{"thumb_cmc_flex", 60}, {"thumb_cmc_abd", 0}}},
  };
  return p;
}

hs::Penetration runsMeasure(const hs::HandProfile& prof, const float* pose) {
  static std::map<const hs::HandProfile*, std::shared_ptr<const hs::HandPenetrationModel>> models;
  auto& m = models[&prof];
  if (!m) m = hs::handPenetrationModel(prof);
  const hs::PosedBatch posed = hs::posedMesh(prof, *m->topo, pose);
  return hs::measurePenetration(m->model, posed.positions.data());
}

// A fold within one body is measured as any other pair of parts: the little finger folded onto
// itself (its distal bone into its proximal one) and the thumb collar through the palm sheet
// reach inside, the rest hand does not (0 exactly).
TEST(Penetration, FoldsWithinOneBodyAreMeasured) {
  const HandCase hand(hs::kDefaultTess, "default");
  for (const Probe& probe : probes()) {
    const std::vector<float> pose = restWith(hand.prof, probe.dofs);
    const hs::Penetration fast = hand.fast(pose.data()), ref = hand.reference(pose.data());
    const hs::Penetration fine = runsMeasure(hand.prof, pose.data());
    std::printf("  %-30s T = 8: %s; T = 16: %s\n", probe.what, describe(fast).c_str(),
                describe(fine).c_str());
    expectSame(fast, ref, probe.what);
    const std::string what = probe.what;
    if (what == "rest") {
      EXPECT_EQ(fast.depth_mm, 0.0) << describe(fast);
      EXPECT_EQ(fine.depth_mm, 0.0) << describe(fine);
      continue;
    }
    for (const hs::Penetration& p : {fast, fine}) {
      EXPECT_GT(p.depth_mm, 1.0) << what << ": " << describe(p);
      EXPECT_EQ(p.inner, p.outer) << what << ": " << describe(p);
    }
    if (what == "little folded") {
      EXPECT_EQ(fine.inner, 4) << describe(fine);
    } else {
      EXPECT_EQ(fine.inner, hs::kPalmBody) << describe(fine);
      const std::set<int> pair = {fine.inner_part, fine.outer_part};
      EXPECT_EQ(pair, (std::set<int>{palmPart(), partId("thumb_metacarpal")})) << describe(fine);
    }
  }
}

// The palm's four knuckle rings share their web points: as one loop closed by one fan (from the
// centroid of all four rings) the palm's closed surface would leave out part of the palm
// under the knuckles. The middle finger pressed into the palm (its PIP flexed past its limit,
// 110 deg): the measure finds the per-ring depth, 1.15 mm deeper than one fan would.
TEST(Penetration, KnuckleRingsAreClosedEachByItsOwnFan) {
  const HandCase hand(hs::kDefaultTess, "default");
  const std::vector<float> pose = restWith(
      hand.prof, {{"middle_mcp_flex", 95}, {"middle_pip_flex", 125}, {"middle_dip_flex", 80}});
  const std::vector<float> pos = positionsOf(hand.prof, hand.topo, pose.data());
  const hs::Penetration fast = hs::measurePenetration(hand.model, pos.data());
  const hs::Penetration per_ring = referencePenetration(hand.soup, hand.ref, pos);
  const hs::Penetration one_fan =
      referencePenetration(hand.soup, refModel(hand.soup, Loops::kConnected), pos);
  std::printf("  middle finger in the palm: %s; one fan over the four rings: %s\n",
              describe(fast).c_str(), describe(one_fan).c_str());
  expectSame(fast, per_ring, "per ring");
  EXPECT_EQ(fast.inner_part, partId("middle_distal")) << describe(fast);
  EXPECT_EQ(fast.outer_part, palmPart()) << describe(fast);
  EXPECT_GT(per_ring.depth_mm, one_fan.depth_mm + 1.0);
}

// The runs measure at kPenetrationTess whatever their own tessellation: a pose evaluated again
// at T = 16 when the run's differs, its own mesh when the run is at T = 16; the same answer.
TEST(Penetration, RunsMeasureAtOneTessellation) {
  const hs::HandProfile& prof = profileNamed("default");
  const auto model = hs::handPenetrationModel(prof);
  ASSERT_EQ(model->topo->tess, hs::kPenetrationTess);
  std::vector<std::vector<float>> poses;
  for (const Probe& probe : probes()) poses.push_back(restWith(prof, probe.dofs));
  const std::vector<float> random = hs::randomPoses(prof, 5, 3);
  for (size_t i = 0; i < 3; ++i)
    poses.emplace_back(random.begin() + std::ptrdiff_t(i * hs::kNumDofs),
                       random.begin() + std::ptrdiff_t((i + 1) * hs::kNumDofs));
  for (int tess : {4, hs::kDefaultTess, hs::kPenetrationTess}) {
    const hs::Topology topo = hs::buildTopology(tess, prof.rig);
    for (size_t i = 0; i < poses.size(); ++i) {
      const std::vector<float> run = positionsOf(prof, topo, poses[i].data());
      const hs::Penetration p =
          hs::measureHandPenetration(*model, prof.rig, poses[i].data(), topo, run.data());
      const hs::Penetration truth = runsMeasure(prof, poses[i].data());
      EXPECT_EQ(p.depth_mm, truth.depth_mm) << "T = " << tess << ", pose " << i;
      EXPECT_EQ(p.inner_part, truth.inner_part) << "T = " << tess << ", pose " << i;
      EXPECT_EQ(p.outer_part, truth.outer_part) << "T = " << tess << ", pose " << i;
    }
  }
}

} // namespace
