// handsynth: software z-buffer rasterizer (depth, normal, part maps of one view).
//
// Per call: (1) every vertex to camera space and, when it lies in front of the near plane and
// inside a wide guard band, to fixed-point pixel coordinates (8 subpixel bits) with 1/z and
// normal/z (vectorized over blocks of 16); (2) a branch-free pass over the triangles keeps
// those facing the camera (exact integer signed area) with a pixel centre in their box, and
// those needing clipping; the kept ones are then set up: near-plane / guard-band clipping in
// camera space only where needed, integer edge functions stepped across the box with the
// top-left rule, and (1/z, n/z) interpolated linearly on screen in one 4-float vector; the
// z-buffer holds 1/z (larger is nearer) and the normal map the unnormalized n/z; (3) a resolve
// pass turns 1/z into z and normalizes the normals (the only per-pixel division and square
// root) and writes the background.
#include "host/render/raster.h"

#include "host/util/error.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace hs {

namespace {

constexpr int kSubBits = 8; // subpixel precision of the snapped vertex coordinates
constexpr int64_t kSub = int64_t(1) << kSubBits;
constexpr int64_t kHalf = kSub / 2; // pixel centre offset, fixed point
// Vertices with |u| or |v| beyond kFastGuardPx go through the clipper, which cuts triangles at
// kClipGuardPx: coordinates stay below 2^28 in fixed point, so edge functions (products of two
// differences < 2^29) fit in int64 with room to spare.
constexpr float kFastGuardPx = float(1 << 20);
constexpr float kClipGuardPx = float(1 << 19);

typedef float F4 __attribute__((vector_size(16))); // (1/z, nx/z, ny/z, nz/z)

// floor(v / kSub) for any sign (the bias keeps the shifted value non-negative).
inline int64_t floorDivSub(int64_t v) {
  constexpr int64_t kBias = int64_t(1) << 40;
  return ((v + kBias) >> kSubBits) - (kBias >> kSubBits);
}

constexpr int kBlock = 16; // vertices per vectorized transform step

// Clamp to the guard band that maps NaN to -kFastGuardPx (float -> int conversion of NaN or of
// huge values is undefined); std::max(lo, x) returns lo for NaN x.
inline float clampGuard(float x) {
  return std::min(kFastGuardPx, std::max(-kFastGuardPx, x));
}

struct Intrinsics {
  float fx, fy, cx, cy;
};

constexpr int32_t kNeedsClip = std::numeric_limits<int32_t>::min(); // RasterVertex::x marker

// Snaps a camera-space point with z >= kNearMm to a vertex record and its attributes (1/z, n/z).
inline RasterVertex makeVertex(const Intrinsics& k, const float* p, const float* n, float* attr) {
  const float w = 1.0f / p[2];
  const float u = clampGuard(k.fx * p[0] * w + k.cx);
  const float v = clampGuard(k.fy * p[1] * w + k.cy);
  attr[0] = w;
  attr[1] = n[0] * w;
  attr[2] = n[1] * w;
  attr[3] = n[2] * w;
  return {int32_t(std::nearbyint(u * float(kSub))), int32_t(std::nearbyint(v * float(kSub)))};
}

// Camera-space position and normal of one vertex (the one formula, so every copy rounds alike).
inline void toCameraSpace(const float* m, const float* p, const float* n, float* pc, float* nc) {
  pc[0] = m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[3];
  pc[1] = m[4] * p[0] + m[5] * p[1] + m[6] * p[2] + m[7];
  pc[2] = m[8] * p[0] + m[9] * p[1] + m[10] * p[2] + m[11];
  nc[0] = m[0] * n[0] + m[1] * n[1] + m[2] * n[2];
  nc[1] = m[4] * n[0] + m[5] * n[1] + m[6] * n[2];
  nc[2] = m[8] * n[0] + m[9] * n[1] + m[10] * n[2];
}

// kCount vertices to snapped screen records and attributes, written as plain loops over the
// block so the compiler vectorizes them (no calls, no branches). Returns whether any vertex
// needs clipping.
template <int kCount>
inline bool transformBlock(const float* m, const Intrinsics& k, const float* __restrict pos,
                           const float* __restrict nrm, RasterVertex* __restrict out,
                           float* __restrict attr) {
  float px[kCount], py[kCount], pz[kCount], qx[kCount], qy[kCount], qz[kCount];
  for (int i = 0; i < kCount; ++i) {
    float pc[3], nc[3];
    toCameraSpace(m, pos + i * 3, nrm + i * 3, pc, nc);
    px[i] = pc[0];
    py[i] = pc[1];
    pz[i] = pc[2];
    qx[i] = nc[0];
    qy[i] = nc[1];
    qz[i] = nc[2];
  }
  int32_t sx[kCount], sy[kCount];
  float sw[kCount];
  int slow = 0;
  // Branch-free (bitwise &, min/max) so the loop vectorizes.
  for (int i = 0; i < kCount; ++i) {
    const float w = 1.0f / std::max(kNearMm, pz[i]);
    const float u = k.fx * px[i] * w + k.cx, v = k.fy * py[i] * w + k.cy;
    const float nsum = qx[i] + qy[i] + qz[i];
    // NaN fails every comparison, so it lands in the clipper, which drops it.
    const bool fast = (pz[i] >= kNearMm) & (u > -kFastGuardPx) & (u < kFastGuardPx) &
                      (v > -kFastGuardPx) & (v < kFastGuardPx) & (nsum - nsum == 0.0f);
    const int32_t x = int32_t(std::nearbyint(clampGuard(u) * float(kSub)));
    sx[i] = fast ? x : kNeedsClip;
    slow += int(!fast); // an int sum, not a bool |=, so the loop vectorizes
    sy[i] = int32_t(std::nearbyint(clampGuard(v) * float(kSub)));
    sw[i] = w;
  }
  for (int i = 0; i < kCount; ++i) {
    out[i].x = sx[i];
    out[i].y = sy[i];
    attr[i * 4] = sw[i];
    attr[i * 4 + 1] = qx[i] * sw[i];
    attr[i * 4 + 2] = qy[i] * sw[i];
    attr[i * 4 + 3] = qz[i] * sw[i];
  }
  return slow != 0;
}

struct Target {
  float* depth;  // 1/z during rasterization
  float* normal; // n/z (unnormalized) during rasterization
  uint32_t* part;
  int width, height;
  // Bounding box of the pixels written, empty to start with (x1 < x0).
  int x0 = std::numeric_limits<int>::max(), y0 = std::numeric_limits<int>::max();
  int x1 = -1, y1 = -1;
};

// One triangle in fixed-point screen space. Counter-clockwise seen from outside in hand space
// becomes a negative signed area in pixel coordinates (y down): those are the front faces.
[[gnu::always_inline]] inline void drawTriangle(Target& t, const RasterVertex* a,
                                                const RasterVertex* b, const RasterVertex* c,
                                                const float* attr_a, const float* attr_b,
                                                const float* attr_c, uint32_t part,
                                                bool cull_back) {
  int64_t area = (int64_t(b->x) - a->x) * (int64_t(c->y) - a->y) -
                 (int64_t(c->x) - a->x) * (int64_t(b->y) - a->y);
  if (area < 0) {
    std::swap(b, c); // front face: make the area positive so "inside" is E >= 0 on all edges
    std::swap(attr_b, attr_c);
    area = -area;
  } else if (area == 0 || cull_back) {
    return;
  }
  // Pixels whose centres (i + 0.5, j + 0.5) lie in the box.
  const int64_t xmin = std::min(a->x, std::min(b->x, c->x)),
                xmax = std::max(a->x, std::max(b->x, c->x));
  const int64_t ymin = std::min(a->y, std::min(b->y, c->y)),
                ymax = std::max(a->y, std::max(b->y, c->y));
  const int ix0 = int(std::max<int64_t>(0, floorDivSub(xmin - kHalf + kSub - 1)));
  const int ix1 = int(std::min<int64_t>(t.width - 1, floorDivSub(xmax - kHalf)));
  const int iy0 = int(std::max<int64_t>(0, floorDivSub(ymin - kHalf + kSub - 1)));
  const int iy1 = int(std::min<int64_t>(t.height - 1, floorDivSub(ymax - kHalf)));
  if (ix0 > ix1 || iy0 > iy1) return; // no pixel centre in the box (common for tiny triangles)

  // Edge functions E_pq(s) = (q - p) x (s - p), exact in int64, at the first pixel centre.
  // Top-left rule: a centre exactly on an edge counts only for top edges (horizontal, interior
  // below) and left edges (interior to the right); the bias of -1 makes E >= 0 mean E > 0 on
  // the others, so a shared edge (traversed in opposite directions) has exactly one owner.
  const int64_t px = int64_t(ix0) * kSub + kHalf, py = int64_t(iy0) * kSub + kHalf;
  int64_t row[3], step_x[3], step_y[3];
  const RasterVertex* from[3] = {a, b, c};
  const RasterVertex* to[3] = {b, c, a};
  for (int k = 0; k < 3; ++k) {
    const int64_t dx = int64_t(to[k]->x) - from[k]->x, dy = int64_t(to[k]->y) - from[k]->y;
    const bool top_left = dy < 0 || (dy == 0 && dx > 0);
    row[k] = dx * (py - from[k]->y) - dy * (px - from[k]->x) - (top_left ? 0 : 1);
    step_x[k] = -dy * kSub;
    step_y[k] = dx * kSub;
  }

  // Screen-space plane of (1/z, n/z) from the snapped vertices: value at the first pixel
  // centre and per-pixel gradients (one division per triangle).
  F4 fa, fb, fc;
  std::memcpy(&fa, attr_a, sizeof(F4));
  std::memcpy(&fb, attr_b, sizeof(F4));
  std::memcpy(&fc, attr_c, sizeof(F4));
  const F4 d1 = fb - fa, d2 = fc - fa;
  const float dx1 = float(b->x - a->x), dy1 = float(b->y - a->y);
  const float dx2 = float(c->x - a->x), dy2 = float(c->y - a->y);
  const float scale = float(kSub) / float(area); // fixed-point area -> per-pixel gradient
  const F4 gx = (d1 * dy2 - d2 * dy1) * scale;
  const F4 gy = (d2 * dx1 - d1 * dx2) * scale;
  const float ox = float(px - a->x) / float(kSub), oy = float(py - a->y) / float(kSub);
  F4 frow = fa + gx * ox + gy * oy;

  const int box_w = ix1 - ix0 + 1;
  const int count = box_w * (iy1 - iy0 + 1);
  if (count <= 64) {
    // The box as one flat loop (row changes by selects): one loop exit to mispredict per triangle
    // instead of one per row. Branch-free body (selects, unconditional stores): the coverage
    // pattern of a small triangle's pixels is not predictable, a mispredicted branch costs more
    // than the stores.
    const size_t next_row = size_t(t.width) - size_t(box_w) + 1; // pixel step at a row end
    int64_t wrap[3];
    for (int k = 0; k < 3; ++k) wrap[k] = step_y[k] - (box_w - 1) * step_x[k];
    const F4 wrap_f = gy - gx * float(box_w - 1);
    int64_t e0 = row[0], e1 = row[1], e2 = row[2];
    F4 f = frow;
    size_t p = size_t(iy0) * size_t(t.width) + size_t(ix0);
    int i = 0;
    for (int n = 0; n < count; ++n) {
      const float old_w = t.depth[p];
      const bool pass = ((e0 | e1 | e2) >= 0) & (f[0] > old_w);
      t.depth[p] = pass ? f[0] : old_w;
      t.normal[p * 3] = pass ? f[1] : t.normal[p * 3];
      t.normal[p * 3 + 1] = pass ? f[2] : t.normal[p * 3 + 1];
      t.normal[p * 3 + 2] = pass ? f[3] : t.normal[p * 3 + 2];
      t.part[p] = pass ? part : t.part[p];
      const bool row_end = ++i == box_w;
      i = row_end ? 0 : i;
      e0 += row_end ? wrap[0] : step_x[0];
      e1 += row_end ? wrap[1] : step_x[1];
      e2 += row_end ? wrap[2] : step_x[2];
      f += row_end ? wrap_f : gx;
      p += row_end ? next_row : 1;
    }
  } else {
    // Larger triangles: row by row, restarting each row from its own start value so that float
    // rounding does not accumulate across the box.
    const int width = t.width;
    for (int y = iy0; y <= iy1; ++y) {
      int64_t e0 = row[0], e1 = row[1], e2 = row[2];
      F4 f = frow;
      float* depth = t.depth + size_t(y) * width;
      float* normal = t.normal + size_t(y) * width * 3;
      uint32_t* part_row = t.part + size_t(y) * width;
      for (int x = ix0; x <= ix1; ++x) {
        const float old_w = depth[x];
        const bool pass = ((e0 | e1 | e2) >= 0) & (f[0] > old_w);
        depth[x] = pass ? f[0] : old_w;
        normal[3 * x] = pass ? f[1] : normal[3 * x];
        normal[3 * x + 1] = pass ? f[2] : normal[3 * x + 1];
        normal[3 * x + 2] = pass ? f[3] : normal[3 * x + 2];
        part_row[x] = pass ? part : part_row[x];
        e0 += step_x[0];
        e1 += step_x[1];
        e2 += step_x[2];
        f += gx;
      }
      row[0] += step_y[0];
      row[1] += step_y[1];
      row[2] += step_y[2];
      frow += gy;
    }
  }
  t.x0 = std::min(t.x0, ix0);
  t.x1 = std::max(t.x1, ix1);
  t.y0 = std::min(t.y0, iy0);
  t.y1 = std::max(t.y1, iy1);
}

// keep[i] = 1 if triangle i can cover a pixel centre or needs clipping, else 0. Plain loads and
// selects only, so the loop vectorizes (gathers) where the target has them.
template <bool kCull>
void markVisible(const RasterVertex* __restrict screen, const uint32_t* __restrict indices,
                 uint32_t* __restrict keep, size_t triangle_count, int width, int height) {
  const int64_t x_hi = width - 1, y_hi = height - 1;
  for (size_t i = 0; i < triangle_count; ++i) {
    const size_t i0 = indices[i * 3], i1 = indices[i * 3 + 1], i2 = indices[i * 3 + 2];
    // Member by member (a whole-struct copy keeps GCC from vectorizing).
    const int64_t ax = screen[i0].x, ay = screen[i0].y;
    const int64_t bx = screen[i1].x, by = screen[i1].y;
    const int64_t cx = screen[i2].x, cy = screen[i2].y;
    const int64_t area = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay);
    const bool facing = kCull ? area < 0 : area != 0;
    const int64_t ix0 =
        std::max<int64_t>(0, floorDivSub(std::min(ax, std::min(bx, cx)) - kHalf + kSub - 1));
    const int64_t ix1 = std::min(x_hi, floorDivSub(std::max(ax, std::max(bx, cx)) - kHalf));
    const int64_t iy0 =
        std::max<int64_t>(0, floorDivSub(std::min(ay, std::min(by, cy)) - kHalf + kSub - 1));
    const int64_t iy1 = std::min(y_hi, floorDivSub(std::max(ay, std::max(by, cy)) - kHalf));
    const bool clip = (ax == kNeedsClip) | (bx == kNeedsClip) | (cx == kNeedsClip);
    keep[i] = uint32_t(clip | (facing & (ix0 <= ix1) & (iy0 <= iy1)));
  }
}

struct ClipVertex {
  float p[3], n[3];
  int64_t source; // original vertex index, -1 for a point made by clipping
};

inline bool lexLess(const ClipVertex& a, const ClipVertex& b) {
  if (a.p[0] != b.p[0]) return a.p[0] < b.p[0];
  if (a.p[1] != b.p[1]) return a.p[1] < b.p[1];
  return a.p[2] < b.p[2];
}

// Plane a x + b y + c z + d >= 0 (inside).
struct Plane {
  float a, b, c, d;
  float eval(const float* p) const { return a * p[0] + b * p[1] + c * p[2] + d; }
};

// Sutherland-Hodgman against one plane. Each crossing point is computed from its edge's end
// points in a canonical (lexicographic) order, so the two triangles sharing an edge get the
// bit-identical point and the shared clipped edge stays watertight.
int clipPolygon(const ClipVertex* in, int count, ClipVertex* out, const Plane& plane,
                bool snap_near) {
  int n = 0;
  for (int i = 0; i < count; ++i) {
    const ClipVertex& cur = in[i];
    const ClipVertex& next = in[(i + 1) % count];
    const bool cur_in = plane.eval(cur.p) >= 0, next_in = plane.eval(next.p) >= 0;
    if (cur_in) out[n++] = cur;
    if (cur_in != next_in) {
      const bool swap = lexLess(next, cur);
      const ClipVertex& p = swap ? next : cur;
      const ClipVertex& q = swap ? cur : next;
      const float dp = plane.eval(p.p), dq = plane.eval(q.p);
      const float s = dp / (dp - dq);
      ClipVertex& r = out[n++];
      for (int k = 0; k < 3; ++k) {
        r.p[k] = p.p[k] + s * (q.p[k] - p.p[k]);
        r.n[k] = p.n[k] + s * (q.n[k] - p.n[k]);
      }
      if (snap_near) r.p[2] = -plane.d; // exactly on the near plane, never behind it
      r.source = -1;
    }
  }
  return n;
}

// A triangle with a vertex behind the near plane or far off-screen: clip in camera space against
// z = kNearMm and the guard band, then rasterize the fan of the remaining polygon.
void drawClipped(Target& t, const RasterScratch& s, const Intrinsics& k, const uint32_t* tri,
                 uint32_t part, bool cull_back) {
  constexpr int kMaxVerts = 3 + 5; // each plane adds at most one vertex
  ClipVertex buf[2][kMaxVerts];
  for (int i = 0; i < 3; ++i) {
    ClipVertex& v = buf[0][i];
    for (int c = 0; c < 3; ++c) {
      v.p[c] = s.cam[size_t(tri[i]) * 3 + c];
      v.n[c] = s.cam_normal[size_t(tri[i]) * 3 + c];
      if (!std::isfinite(v.p[c]) || !std::isfinite(v.n[c])) return; // garbage in: draw nothing
    }
    v.source = tri[i];
  }
  const float g = kClipGuardPx;
  const Plane planes[5] = {
      {0, 0, 1, -kNearMm},     // z >= near
      {-k.fx, 0, g - k.cx, 0}, // u <= g
      {k.fx, 0, g + k.cx, 0},  // u >= -g
      {0, -k.fy, g - k.cy, 0}, // v <= g
      {0, k.fy, g + k.cy, 0},  // v >= -g
  };
  int count = 3, cur = 0;
  for (int p = 0; p < 5 && count >= 3; ++p) {
    count = clipPolygon(buf[cur], count, buf[1 - cur], planes[p], p == 0);
    cur = 1 - cur;
  }
  if (count < 3) return;
  RasterVertex rv[kMaxVerts];
  float attr[kMaxVerts][4];
  const float* attr_of[kMaxVerts];
  for (int i = 0; i < count; ++i) {
    const ClipVertex& v = buf[cur][i];
    // Unclipped vertices keep their own snapped record, bit-identical to their neighbours'.
    if (v.source >= 0 && s.screen[size_t(v.source)].x != kNeedsClip) {
      rv[i] = s.screen[size_t(v.source)];
      attr_of[i] = &s.attr[size_t(v.source) * 4];
    } else {
      rv[i] = makeVertex(k, v.p, v.n, attr[i]);
      attr_of[i] = attr[i];
    }
  }
  for (int i = 1; i + 1 < count; ++i)
    drawTriangle(t, &rv[0], &rv[i], &rv[i + 1], attr_of[0], attr_of[i], attr_of[i + 1], part,
                 cull_back);
}

} // namespace

void RasterMaps::resize(int w, int h) {
  width = w;
  height = h;
  const size_t n = size_t(std::max(w, 0)) * size_t(std::max(h, 0));
  depth.resize(n);
  normal.resize(n * 3);
  part.resize(n);
  clear();
}

void RasterMaps::clear() {
  std::fill(depth.begin(), depth.end(), std::numeric_limits<float>::infinity());
  std::fill(normal.begin(), normal.end(), 0.0f);
  std::fill(part.begin(), part.end(), 0u);
}

void rasterize(RasterMaps& maps, RasterScratch& scratch, const Camera& camera,
               const float* positions, const float* normals, size_t vertex_count,
               const uint32_t* indices, size_t triangle_count, const uint8_t* part_ids,
               bool cull_back) {
  const int width = camera.width, height = camera.height;
  if (width < 1 || height < 1 || !(camera.fx > 0) || !(camera.fy > 0) ||
      !std::isfinite(camera.cx) || !std::isfinite(camera.cy))
    throw Error("rasterize: camera \"" + camera.name + "\" has an invalid image size (" +
                std::to_string(width) + "x" + std::to_string(height) +
                ") or intrinsics (fx, fy must be > 0, cx, cy finite)");
  uint32_t max_index = 0;
  for (size_t i = 0; i < triangle_count * 3; ++i) max_index = std::max(max_index, indices[i]);
  if (triangle_count > 0 && max_index >= vertex_count)
    throw Error("rasterize: camera \"" + camera.name + "\": triangle index " +
                std::to_string(max_index) + " out of range (" + std::to_string(vertex_count) +
                " vertices)");

  // The maps are written in full by the resolve pass below: only the z-buffer (1/z, 0 = far)
  // needs clearing first.
  const size_t pixels = size_t(width) * size_t(height);
  maps.width = width;
  maps.height = height;
  maps.depth.resize(pixels);
  maps.normal.resize(pixels * 3);
  maps.part.resize(pixels);
  std::memset(maps.depth.data(), 0, pixels * sizeof(float));

  // (1) Vertices.
  scratch.screen.resize(vertex_count);
  scratch.attr.resize(vertex_count * 4);
  const Intrinsics k{float(camera.fx), float(camera.fy), float(camera.cx), float(camera.cy)};
  float m[12];
  for (int i = 0; i < 12; ++i) m[i] = float(camera.camera_from_hand[i]);
  RasterVertex* screen = scratch.screen.data();
  float* attr = scratch.attr.data();
  bool any_clip = false;
  size_t v = 0;
  for (; v + kBlock <= vertex_count; v += kBlock)
    any_clip |=
        transformBlock<kBlock>(m, k, positions + v * 3, normals + v * 3, screen + v, attr + v * 4);
  for (; v < vertex_count; ++v)
    any_clip |=
        transformBlock<1>(m, k, positions + v * 3, normals + v * 3, screen + v, attr + v * 4);
  // Camera-space copies only for the clipper (rare: a vertex behind the near plane or far
  // off-screen), so the common case writes nothing it does not need.
  if (any_clip) {
    scratch.cam.resize(vertex_count * 3);
    scratch.cam_normal.resize(vertex_count * 3);
    for (size_t i = 0; i < vertex_count; ++i)
      toCameraSpace(m, positions + i * 3, normals + i * 3, &scratch.cam[i * 3],
                    &scratch.cam_normal[i * 3]);
  }

  // (2) Triangles.
  Target t{maps.depth.data(), maps.normal.data(), maps.part.data(), width, height};
  // Pass 1, branch-free: which triangles can cover a pixel (facing the camera or not culled, a
  // pixel centre in their box) or need clipping. Most triangles of a small mesh are rejected
  // here, without the branch mispredictions of a data-dependent early exit per triangle.
  scratch.keep.resize(triangle_count);
  uint32_t* keep = scratch.keep.data();
  if (cull_back)
    markVisible<true>(screen, indices, keep, triangle_count, width, height);
  else
    markVisible<false>(screen, indices, keep, triangle_count, width, height);
  // Compaction, branch-free: keep[] becomes the list of the kept triangles' indices.
  size_t kept = 0;
  for (size_t i = 0; i < triangle_count; ++i) {
    const uint32_t flag = keep[i];
    keep[kept] = uint32_t(i);
    kept += flag;
  }
  // Pass 2: the kept triangles.
  for (size_t n = 0; n < kept; ++n) {
    const uint32_t* tri = indices + size_t(keep[n]) * 3;
    const RasterVertex* a = screen + tri[0];
    const RasterVertex* b = screen + tri[1];
    const RasterVertex* c = screen + tri[2];
    const uint32_t part = part_ids[tri[0]];
    if (a->x != kNeedsClip && b->x != kNeedsClip && c->x != kNeedsClip)
      drawTriangle(t, a, b, c, attr + size_t(tri[0]) * 4, attr + size_t(tri[1]) * 4,
                   attr + size_t(tri[2]) * 4, part, cull_back);
    else
      drawClipped(t, scratch, k, tri, part, cull_back);
  }

  // (3) Resolve: z = 1/w and unit normals where covered, background elsewhere.
  const float inf = std::numeric_limits<float>::infinity();
  float* depth = maps.depth.data();
  float* normal = maps.normal.data();
  uint32_t* part = maps.part.data();
  auto background = [&](size_t begin, size_t end) {
    std::fill(depth + begin, depth + end, inf);
    std::fill(normal + begin * 3, normal + end * 3, 0.0f);
    std::fill(part + begin, part + end, 0u);
  };
  if (t.x1 < t.x0) {
    background(0, pixels);
    return;
  }
  background(0, size_t(t.y0) * width);
  for (int y = t.y0; y <= t.y1; ++y) {
    const size_t row = size_t(y) * width;
    background(row, row + t.x0);
    // Branch-free (selects only) so it vectorizes.
    for (size_t p = row + t.x0; p <= row + size_t(t.x1); ++p) {
      const float w = depth[p];
      const bool hit = w > 0;
      float* n = normal + p * 3;
      const float len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
      const float s = hit && len2 > 0 ? 1.0f / std::sqrt(len2) : 0.0f;
      depth[p] = hit ? 1.0f / (hit ? w : 1.0f) : inf; // no division by zero
      n[0] = hit ? n[0] * s : 0.0f;
      n[1] = hit ? n[1] * s : 0.0f;
      n[2] = hit ? n[2] * s : 0.0f;
      part[p] = hit ? part[p] : 0u;
    }
    background(row + t.x1 + 1, row + width);
  }
  background(size_t(t.y1 + 1) * width, pixels);
}

} // namespace hs
