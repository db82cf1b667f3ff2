/*
 * handsynth kernel module: the control nets of one chain (MODEL sections 4-7). Each bone's
 * upper patch from the paper's cross-section, the bottom patch by reflection, the joins between
 * consecutive bones (the paper's C1/C0 rule or our ball joints), and our fingertip pad and
 * caps. Orientation: u runs across the bone, v along it on the upper patch and backwards on
 * the bottom patch, so that d/du x d/dv points out of the hand on both.
 * Needs hs_vec.h, hs_layout.h, hs_rig.h, hs_skeleton.h.
 */
#ifndef HANDSYNTH_KERNELS_HS_CHAIN_NETS_H
#define HANDSYNTH_KERNELS_HS_CHAIN_NETS_H

/* Cross-section polygon of MODEL section 4: s = (-1,-1,1,1), h = (0,1,1,0). */
HS_FN float hs_section_s(int i) {
  return i < 2 ? -1.0f : 1.0f;
}
HS_FN float hs_section_h(int i) {
  return (i == 1 || i == 2) ? 1.0f : 0.0f;
}

/* Upper patch of a bone, unjoined (MODEL section 4, vector form of eqs. (1)-(9)):
 *   H[i][j] = start + (j/3) L d + s_i w e + h_i t n. */
HS_FN HsVec3 hs_upper_point(HsBone b, float w, float t, int i, int j) {
  HsVec3 p = hs_add(b.start, hs_scale(b.d, b.length * (float)j / 3.0f));
  p = hs_add(p, hs_scale(b.e, hs_section_s(i) * w));
  return hs_add(p, hs_scale(b.n, hs_section_h(i) * t));
}

/* Bottom patch from the upper one (MODEL eq. (10)): columns 0 and 3 are shared, columns 1 and
 * 2 are the point reflection of the upper inner points through the shared side points, and v
 * runs the other way, so D[i][3 - j] pairs with H[i][j] and the normal points out. */
HS_FN void hs_reflect_bottom(HS_GLOBAL float* bottom, HS_GLOBAL const float* upper,
                             HS_RIG const float* weight) {
  int j;
  for (j = 0; j < 4; ++j) {
    HsVec3 h0 = hs_fetch_point(upper, 0, j), h3 = hs_fetch_point(upper, 3, j);
    HsVec3 d1 = hs_sub(hs_scale(h0, 2.0f), hs_fetch_point(upper, 1, j));
    HsVec3 d2 = hs_sub(hs_scale(h3, 2.0f), hs_fetch_point(upper, 2, j));
    hs_store_point(bottom, 0, 3 - j, h0, weight[0]);
    hs_store_point(bottom, 1, 3 - j, d1, weight[1]);
    hs_store_point(bottom, 2, 3 - j, d2, weight[2]);
    hs_store_point(bottom, 3, 3 - j, h3, weight[3]);
  }
}

/* Quarter-circle Bezier constant: 4/3 (sqrt(2) - 1). */
#define HS_KAPPA 0.5522847498f

/* Fingertip pad (ours; HsRig.tip_pad, the paper's fingers have none): the distal bone's row 2
 * side points move pad / 2 toward the palm, so eq. (10)'s reflection through them puts the two
 * palm points of that row pad deeper and leaves the back as it was. Row 2 only: rows 0-1 carry
 * the DIP join (C1), and the tip dome's row 1 is tilted to match (G1 across the tip ring, in
 * hs_chain_net). The pad's surface depth at its centre (u = 1/2, v = 2/3) is
 * (4/9)(3/4 + 1/8) pad = 0.39 pad with weights 1; the bottom patch is rebuilt here. */
HS_FN void hs_tip_pad(HS_GLOBAL float* chain, HsBone tip, float pad, HS_RIG const float* weight) {
  HS_GLOBAL float* distal = hs_patch(chain, hs_upper_patch(HS_TIP_BONE));
  int i;
  for (i = 0; i < 4; i += 3)
    hs_store_point(distal, i, 2, hs_sub(hs_fetch_point(distal, i, 2), hs_scale(tip.n, 0.5f * pad)),
                   weight[i]);
  hs_reflect_bottom(hs_patch(chain, hs_bottom_patch(HS_TIP_BONE)), distal, weight);
}

/* Dome cap on the ring row `ring` of an upper patch (our addition, the paper has no caps):
 * row 0 is the ring itself (shared bit for bit), rows 1-2 follow a quarter circle of axial
 * length `len` along `axis`, row 3 collapses to the apex. `flip` reverses i so that the normal
 * (d/du x d/dv) points out when the dome faces backwards along the bone (wrist end). */
HS_FN void hs_cap_upper(HS_GLOBAL float* cap, HS_GLOBAL const float* upper, int ring, int flip,
                        HsVec3 centre, HsVec3 axis, float len, HS_RIG const float* weight) {
  int i;
  HsVec3 apex = hs_add(centre, hs_scale(axis, len));
  for (i = 0; i < 4; ++i) {
    int src = flip ? 3 - i : i;
    HsVec3 r = hs_fetch_point(upper, src, ring);
    HsVec3 off = hs_sub(r, centre);
    hs_store_point(cap, i, 0, r, weight[src]);
    hs_store_point(cap, i, 1, hs_add(r, hs_scale(axis, HS_KAPPA * len)), weight[src]);
    hs_store_point(cap, i, 2, hs_add(apex, hs_scale(off, HS_KAPPA)), weight[src]);
    hs_store_point(cap, i, 3, apex, weight[src]);
  }
}

/* MODEL section 6 joins of one chain's unjoined upper patches, then the bottom patches (the
 * `paper` profile's rule; see hs_chain_net). chain: the chain's first patch (hs_chain_slot). */
HS_FN void hs_join_paper(const HS_PRIVATE HsSkeleton* sk, int c, HS_GLOBAL float* chain,
                         HS_RIG const float* weight) {
  int b, i;
  /* MODEL section 6, palm side: the bottom patches meet C0, with a crease when the joint
   * bends. Their shared boundary row keeps the side points of the joined back row (the seam
   * must close); its two inner points move from the C1 position (the reflection of the joined
   * back row, the midpoint of their neighbours) toward Q, the mean of the two bones' unjoined
   * bottom end points (eq. (10) on the unjoined rows, on the palm side of the joint), by
   * f = 1 - cos(bend) clamped to [0, 1]: smooth when straight, a sharp crease at 90 deg. */
  HsVec3 crease[HS_BONES_PER_CHAIN - 1][2];
  for (b = 0; b + 1 < HS_BONES_PER_CHAIN; ++b) {
    HS_GLOBAL const float* h1 = hs_patch(chain, hs_upper_patch(b));
    HS_GLOBAL const float* h2 = hs_patch(chain, hs_upper_patch(b + 1));
    float f = 1.0f - hs_dot(sk->bone[hs_bone_index(c, b)].d, sk->bone[hs_bone_index(c, b + 1)].d);
    f = f < 0.0f ? 0.0f : (f > 1.0f ? 1.0f : f);
    for (i = 1; i <= 2; ++i) {
      int side = i == 1 ? 0 : 3;
      HsVec3 s1 = hs_fetch_point(h1, side, 2), s2 = hs_fetch_point(h2, side, 1);
      HsVec3 m_side = hs_scale(hs_add(s1, s2), 0.5f);
      HsVec3 m_in = hs_scale(hs_add(hs_fetch_point(h1, i, 2), hs_fetch_point(h2, i, 1)), 0.5f);
      HsVec3 smooth = hs_sub(hs_scale(m_side, 2.0f), m_in);
      HsVec3 u1 = hs_sub(hs_scale(hs_fetch_point(h1, side, 3), 2.0f), hs_fetch_point(h1, i, 3));
      HsVec3 u2 = hs_sub(hs_scale(hs_fetch_point(h2, side, 0), 2.0f), hs_fetch_point(h2, i, 0));
      HsVec3 q = hs_scale(hs_add(u1, u2), 0.5f);
      crease[b][i - 1] = hs_add(smooth, hs_scale(hs_sub(q, smooth), f));
    }
  }
  /* MODEL section 6, back: C1 midpoint join. */
  for (b = 0; b + 1 < HS_BONES_PER_CHAIN; ++b) {
    HS_GLOBAL float* h1 = hs_patch(chain, hs_upper_patch(b));
    HS_GLOBAL float* h2 = hs_patch(chain, hs_upper_patch(b + 1));
    for (i = 0; i < 4; ++i) {
      HsVec3 m = hs_scale(hs_add(hs_fetch_point(h1, i, 2), hs_fetch_point(h2, i, 1)), 0.5f);
      hs_store_point(h1, i, 3, m, weight[i]);
      hs_store_point(h2, i, 0, m, weight[i]);
    }
  }
  /* MODEL eq. (10): bottom patches by reflection, then the crease rows at the joints (the
   * bottom patch runs v backwards: its row j = 0 is at the bone's end). */
  for (b = 0; b < HS_BONES_PER_CHAIN; ++b)
    hs_reflect_bottom(hs_patch(chain, hs_bottom_patch(b)), hs_patch(chain, hs_upper_patch(b)),
                      weight);
  for (b = 0; b + 1 < HS_BONES_PER_CHAIN; ++b)
    for (i = 1; i <= 2; ++i) {
      hs_store_point(hs_patch(chain, hs_bottom_patch(b)), i, 0, crease[b][i - 1], weight[i]);
      hs_store_point(hs_patch(chain, hs_bottom_patch(b + 1)), i, 3, crease[b][i - 1], weight[i]);
    }
}

/*
 * Ball joints (ours; the default profile's rule, HsRig.joint_rule = HS_JOINT_BALL). The paper's
 * C1 midpoint join places the shared back row at the midpoint of H1[i][2] and H2[i][1], which
 * cuts the corner of a bent joint: from about 60 deg the joint centre leaves the skin and the
 * finger loses volume (a fifth of it in a fist). Here every joint is a ring around the joint
 * centre J instead, in the bisecting frame of the two bones (d_b = the mean direction, n_b,
 * e_b = d_b x n_b), with the two bones' mean half-sizes w, t and c = cos(bend/2),
 * s = sin(bend/2):
 *   back points (i = 1, 2):  R[i] = J + s_i w e_b + t_r n_b,
 *                            t_r = t (m / c + (1 - m) / c^(3/4)),  m = HS_BALL_MITER
 *   palm points (reflected): P[i] = J + s_i w e_b - t_p n_b,
 *                            t_p = max(t, min(t / c^(3/4), f / s))
 *   side points (i = 0, 3):  R[i] = J + s_i w e_b + (t_r - t_p) / 2 n_b
 * The back (the outer side of a flexed joint) is pushed out toward the miter of the two tubes
 * (t / c), which keeps the finger's volume. On the palm side (the inner side) the ring point
 * lies t_p s along each bone from the joint: t / c^(3/4) keeps the joint centre deep, but on a
 * short phalanx bent at both ends (a little finger's middle phalanx at PIP 110 and DIP 90) the
 * two joints would eat its whole palm side; so the shift is held to f = HS_BALL_PALM_SHARE of
 * the bone's share (half its length between two joints, 2L/3 next to an unjoined end), never
 * below the circle about J (t: skin folds there). The side points sit halfway, so eq. (10)'s
 * reflection through them gives exactly P.
 * The rows next to the ring are R[i] -+ a_i d_b on the two bones: the three are collinear and
 * equally spaced, so the join is C1 (tangent and speed) across the ring, the paper's back-side
 * continuity. Handle lengths:
 *   back a_b = min(L/3, (t (1 + HS_BALL_BULGE) - t_r c) / s): L/3 (the unjoined spacing, L the
 *     shorter bone) when straight, shrinking with the bend so that the control polygon, and with
 *     it the surface (convex hull), rises at most HS_BALL_BULGE t above the section's extent;
 *   palm a_p = min(a_b, HS_BALL_PALM_FILL F / (k c)) for both bones, F the palm side's free
 *     length on the bone (its length less the palm points' shifts at joined ends, or its
 *     unjoined rows at L/3, 2L/3) shared by its k joined ends: the palm polygon never folds
 *     back over itself, whatever the neighbouring joint does;
 *   side a_s = (a_b + a_p) / 2, so that the reflection's palm handle is a_p.
 * Measured on the default profile (tests/unit/test_knuckles.cpp): a finger bent to all its limits
 * keeps its volume within about 2%, joint centres stay at least 0.83 of the local half-thickness
 * under the skin.
 * Every control point of a bone lies on its own side of the bisecting plane, so the two bones'
 * surfaces cannot cross at the joint (palm side included). Unjoined ends (the wrist end of
 * bone 0, the tip end of bone 3) keep MODEL section 4's rows. Straight, this is MODEL section
 * 4's unjoined section (t_r = t, a = L/3).
 */
#define HS_BALL_BULGE 0.45f
#define HS_BALL_MITER 0.6f
#define HS_BALL_PALM_FILL 0.8f
#define HS_BALL_PALM_SHARE 0.7f
HS_FN void hs_join_ball(HS_RIG const HsRig* rig, const HS_PRIVATE HsSkeleton* sk, int c,
                        HS_GLOBAL float* chain, HS_RIG const float* weight) {
  int b, i, k;
  HsVec3 db[HS_BONES_PER_CHAIN - 1], eb[HS_BONES_PER_CHAIN - 1], nb[HS_BONES_PER_CHAIN - 1];
  float w[HS_BONES_PER_CHAIN - 1], t[HS_BONES_PER_CHAIN - 1], tr[HS_BONES_PER_CHAIN - 1];
  float tp[HS_BONES_PER_CHAIN - 1];
  float ab[HS_BONES_PER_CHAIN - 1], cos_half[HS_BONES_PER_CHAIN - 1];
  float shift[HS_BONES_PER_CHAIN - 1]; /* the palm points' shift t_p s along either bone */
  for (b = 0; b + 1 < HS_BONES_PER_CHAIN; ++b) {
    HsBone b1 = sk->bone[hs_bone_index(c, b)];
    HsBone b2 = sk->bone[hs_bone_index(c, b + 1)];
    db[b] = hs_normalize(hs_add(b1.d, b2.d));
    eb[b] = hs_normalize(hs_cross(db[b], hs_add(b1.n, b2.n)));
    nb[b] = hs_cross(eb[b], db[b]);
    w[b] = 0.5f * (rig->half_width[c][b] + rig->half_width[c][b + 1]);
    t[b] = 0.5f * (rig->half_height[c][b] + rig->half_height[c][b + 1]);
    /* Half-angle of the bend from its cosine (no inverse trigonometry: both back ends round
     * sqrt alike). */
    float cos_bend = hs_dot(b1.d, b2.d);
    cos_bend = cos_bend > 1.0f ? 1.0f : (cos_bend < -1.0f ? -1.0f : cos_bend);
    float ch = sqrt(0.5f * (1.0f + cos_bend)), sh = sqrt(0.5f * (1.0f - cos_bend));
    float spacing = (b1.length < b2.length ? b1.length : b2.length) / 3.0f;
    float root_half = sqrt(ch);
    float tr34 = t[b] / (root_half * sqrt(root_half));
    tr[b] = HS_BALL_MITER * (t[b] / ch) + (1.0f - HS_BALL_MITER) * tr34;
    tp[b] = tr34;
    for (k = b; k <= b + 1; ++k) {
      float len = sk->bone[hs_bone_index(c, k)].length;
      int both = k > 0 && k + 1 < HS_BONES_PER_CHAIN;
      float share = HS_BALL_PALM_SHARE * (both ? 0.5f * len : 2.0f * len / 3.0f);
      if (tp[b] * sh > share) tp[b] = share / sh;
    }
    tp[b] = tp[b] > t[b] ? tp[b] : t[b];
    float rise = t[b] * (1.0f + HS_BALL_BULGE) - tr[b] * ch;
    ab[b] = sh * spacing > rise ? rise / sh : spacing;
    cos_half[b] = ch;
    shift[b] = tp[b] * sh;
  }
  for (b = 0; b + 1 < HS_BONES_PER_CHAIN; ++b) {
    HsBone b2 = sk->bone[hs_bone_index(c, b + 1)];
    HS_GLOBAL float* h1 = hs_patch(chain, hs_upper_patch(b));
    HS_GLOBAL float* h2 = hs_patch(chain, hs_upper_patch(b + 1));
    float ap = ab[b];
    for (k = b; k <= b + 1; ++k) { /* the two bones at joint b */
      float len = sk->bone[hs_bone_index(c, k)].length;
      float lo = k > 0 ? shift[k - 1] : len / 3.0f;
      float hi = k + 1 < HS_BONES_PER_CHAIN ? len - shift[k] : 2.0f * len / 3.0f;
      float joined = (k > 0 ? 1.0f : 0.0f) + (k + 1 < HS_BONES_PER_CHAIN ? 1.0f : 0.0f);
      float share = HS_BALL_PALM_FILL * (hi - lo) / (joined * cos_half[b]);
      share = share > 0.0f ? share : 0.0f;
      ap = ap < share ? ap : share;
    }
    for (i = 0; i < 4; ++i) {
      int side = i == 0 || i == 3;
      float h = side ? 0.5f * (tr[b] - tp[b]) : tr[b];
      float a = side ? 0.5f * (ab[b] + ap) : ab[b];
      HsVec3 ring =
          hs_add(b2.start, hs_add(hs_scale(eb[b], hs_section_s(i) * w[b]), hs_scale(nb[b], h)));
      hs_store_point(h1, i, 3, ring, weight[i]);
      hs_store_point(h2, i, 0, ring, weight[i]);
      hs_store_point(h1, i, 2, hs_sub(ring, hs_scale(db[b], a)), weight[i]);
      hs_store_point(h2, i, 1, hs_add(ring, hs_scale(db[b], a)), weight[i]);
    }
  }
  for (b = 0; b < HS_BONES_PER_CHAIN; ++b)
    hs_reflect_bottom(hs_patch(chain, hs_bottom_patch(b)), hs_patch(chain, hs_upper_patch(b)),
                      weight);
}

/* Centre of chain c's fingertip dome (the distal bone's end) and its apex, the tip of the
 * skin: the tip cap below is built on these, and the fingertip keypoints are the apexes. */
HS_FN HsVec3 hs_tip_centre(const HS_PRIVATE HsSkeleton* sk, int c) {
  HsBone tip = sk->bone[hs_bone_index(c, HS_TIP_BONE)];
  return hs_add(tip.start, hs_scale(tip.d, tip.length));
}
HS_FN HsVec3 hs_tip_apex(HS_RIG const HsRig* rig, const HS_PRIVATE HsSkeleton* sk, int c) {
  return hs_add(hs_tip_centre(sk, c),
                hs_scale(sk->bone[hs_bone_index(c, HS_TIP_BONE)].d, rig->tip_cap[c]));
}

/*
 * The control nets of chain c: its HS_PATCHES_PER_CHAIN slots, from chain (its first patch,
 * hs_chain_slot(c, 0)) on. Bone patches unjoined (MODEL section 4, and section 7 for the thumb,
 * which is the same formula in its own frame), then the joins between consecutive bones by the
 * rig's joint rule (HS_JOINT_PAPER, hs_join_paper: MODEL section 6, the back's shared row at the
 * midpoint of H1[i][2] and H2[i][1], which makes the three points collinear -> C1, the palm
 * side one shared boundary row -> C0 with a crease; HS_JOINT_BALL: hs_join_ball), then the
 * fingertip pad and the two caps. Under the palm sheet the fixed bones' patches and the wrist
 * caps are built too but not evaluated (host/model/topology.cpp).
 */
HS_FN void hs_chain_net(HS_RIG const HsRig* rig, const HS_PRIVATE HsSkeleton* sk, int c,
                        HS_GLOBAL float* chain) {
  int b, i, j;
  HS_RIG const float* weight = rig->section_weight[c];
  /* Unjoined upper patches. */
  for (b = 0; b < HS_BONES_PER_CHAIN; ++b) {
    HsBone bone = sk->bone[hs_bone_index(c, b)];
    HS_GLOBAL float* upper = hs_patch(chain, hs_upper_patch(b));
    for (i = 0; i < 4; ++i)
      for (j = 0; j < 4; ++j)
        hs_store_point(upper, i, j,
                       hs_upper_point(bone, rig->half_width[c][b], rig->half_height[c][b], i, j),
                       weight[i]);
  }
  if (rig->joint_rule == HS_JOINT_BALL)
    hs_join_ball(rig, sk, c, chain, weight);
  else
    hs_join_paper(sk, c, chain, weight);
  /* Caps: fingertip on the distal bone's end row, wrist dome on the fixed bone's start row. */
  {
    HsBone tip = sk->bone[hs_bone_index(c, HS_TIP_BONE)];
    HsBone fixed = sk->bone[hs_bone_index(c, 0)];
    HsVec3 tip_point = hs_tip_centre(sk, c);
    HS_GLOBAL float* tip_cap = hs_patch(chain, HS_PATCH_TIP_CAP);
    HS_GLOBAL float* wrist_cap = hs_patch(chain, HS_PATCH_WRIST_CAP);
    HS_GLOBAL float* distal = hs_patch(chain, hs_upper_patch(HS_TIP_BONE));
    float pad = rig->tip_pad[c];
    if (pad > 0.0f) hs_tip_pad(chain, tip, pad, weight);
    hs_cap_upper(tip_cap, distal, 3, 0, tip_point, tip.d, rig->tip_cap[c], weight);
    if (pad > 0.0f) /* row 1 of the dome continues the pad's slope (G1 across the tip ring) */
      for (i = 0; i < 4; i += 3)
        hs_store_point(
            tip_cap, i, 1,
            hs_add(hs_fetch_point(tip_cap, i, 1),
                   hs_scale(tip.n, 0.5f * pad * 3.0f * HS_KAPPA * rig->tip_cap[c] / tip.length)),
            weight[i]);
    hs_reflect_bottom(hs_patch(chain, hs_bottom_of(HS_PATCH_TIP_CAP)), tip_cap, weight);
    hs_cap_upper(wrist_cap, hs_patch(chain, hs_upper_patch(0)), 0, 1, fixed.start,
                 hs_scale(fixed.d, -1.0f), rig->wrist_cap[c], weight);
    hs_reflect_bottom(hs_patch(chain, hs_bottom_of(HS_PATCH_WRIST_CAP)), wrist_cap, weight);
  }
}

#endif /* HANDSYNTH_KERNELS_HS_CHAIN_NETS_H */
