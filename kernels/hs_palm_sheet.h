/*
 * handsynth kernel module: the palm sheet and the thumb's collar (ours; the paper models no
 * palm, MODEL section 8). Built after the chains' nets, whose knuckle rows it adopts.
 * Needs hs_vec.h, hs_layout.h, hs_rig.h, hs_skeleton.h, hs_chain_nets.h.
 */
#ifndef HANDSYNTH_KERNELS_HS_PALM_SHEET_H
#define HANDSYNTH_KERNELS_HS_PALM_SHEET_H

/* A cubic Bezier (4 points) cut at t = 1/2 (de Casteljau): out[0..3] the first half, out[3..6]
 * the second (out[3] is the point on the curve). */
HS_FN void hs_split_cubic(const HS_PRIVATE HsVec3* p, HS_PRIVATE HsVec3* out) {
  HsVec3 a = hs_scale(hs_add(p[0], p[1]), 0.5f), b = hs_scale(hs_add(p[1], p[2]), 0.5f);
  HsVec3 c = hs_scale(hs_add(p[2], p[3]), 0.5f);
  HsVec3 ab = hs_scale(hs_add(a, b), 0.5f), bc = hs_scale(hs_add(b, c), 0.5f);
  out[0] = p[0];
  out[1] = a;
  out[2] = ab;
  out[3] = hs_scale(hs_add(ab, bc), 0.5f);
  out[4] = bc;
  out[5] = c;
  out[6] = p[3];
}

/* Cut a patch at u = 1/2 (each row j of 4 points across, de Casteljau): the same surface as two
 * patches, `first` (u in [0, 1/2]) and `second`; first may be the patch itself. Weights 1. */
HS_FN void hs_split_patch_u(HS_GLOBAL float* first, HS_GLOBAL float* second,
                            HS_GLOBAL const float* patch) {
  int i, j;
  for (j = 0; j < 4; ++j) {
    HsVec3 p[4], q[7];
    for (i = 0; i < 4; ++i) p[i] = hs_fetch_point(patch, i, j);
    hs_split_cubic(p, q);
    for (i = 0; i < 4; ++i) {
      hs_store_point(first, i, j, q[i], 1.0f);
      hs_store_point(second, i, j, q[3 + i], 1.0f);
    }
  }
}

/* The upper patch of finger k's proximal bone (bone 1), whose row 0 is the finger's knuckle
 * ring; its bottom patch is hs_bottom_of it. */
HS_FN int hs_knuckle_slot(int k) {
  return hs_chain_slot(hs_finger_chain(k), hs_upper_patch(1));
}

/* Row 2 of a palm column at point i of a finger's knuckle ring: the ring point minus ratio
 * times the finger's handle there (collinear: G1 across the ring). h, hb: the finger's first
 * upper and bottom patches; palmar selects the bottom ring (its upper-order row 0 is stored
 * row 3, row 1 stored row 2). */
HS_FN HsVec3 hs_palm_row2(HS_GLOBAL const float* h, HS_GLOBAL const float* hb, int i, float ratio,
                          int palmar) {
  HsVec3 ring = palmar ? hs_fetch_point(hb, i, 3) : hs_fetch_point(h, i, 0);
  HsVec3 next = palmar ? hs_fetch_point(hb, i, 2) : hs_fetch_point(h, i, 1);
  return hs_sub(ring, hs_scale(hs_sub(next, ring), ratio));
}

/* The collar's row 1 with the backward part of its handle (row 1 - lens) along the chord from
 * the lens to row 2 mirrored forward: the v-curve never leaves the lens away from row 2 (a hook
 * at the lens when the thumb swings far). Unchanged when the handle points forward. */
HS_FN HsVec3 hs_collar_forward(HsVec3 lens, HsVec3 row1, HsVec3 row2) {
  HsVec3 d = hs_sub(row1, lens), chord = hs_sub(row2, lens);
  float back = hs_dot(d, chord) / hs_dot(chord, chord);
  return back < 0.0f ? hs_sub(row1, hs_scale(chord, 2.0f * back)) : row1;
}

/*
 * The palm sheet (ours; HsRig.palm_rule = HS_PALM_SHEET, the default profile). It replaces
 * the fixed bones' tubes and wrist domes with one closed surface from the knuckles to the
 * forearm:
 *   - Two rows of 4 dorsal and 4 palmar columns (k = 0 index .. 3 little). Neighbouring columns
 *     share their side columns; the dorsal and palmar little-finger columns share the ulnar
 *     edge. The proximal row (wrist to the mid-palm section) is rigid: the profile's
 *     cross-sections (dorsal arch, palm hollow, hypothenar; host/model/palm.cpp), G1 along z with
 *     the forearm and the distal row. The distal row: rows 0-1 rigid (the mid-palm section and
 *     its handle), row 3 the knuckle ring, row 2 its handle.
 *   - Knuckle ring of finger k: the ball ring of hs_join_ball at the MCP, except its two side
 *     points, which are the fixed web points W[k], W[k + 1] shared with the neighbouring
 *     fingers. The finger's first patch starts on this ring with the ball join's handle, the
 *     palm ends on it with ratio times that handle: collinear rows, so the knuckle is G1 across
 *     the ring on both sides. At a web point between two fingers the palm's handle row takes the
 *     mean of the two fingers' row-2 points (fixed at rest on the back, following them on the
 *     palm side), so the rings' V there stays in the distal row; C0 at the web points.
 *   - The thumb's collar replaces the thumb metacarpal's two patches: from the lens (the radial
 *     sides of the dorsal and palmar index columns, one cubic per palm row) to the thumb's MCP
 *     ring with the ball join's rows there, in two halves (one per lens cubic; the ring rows cut
 *     at u = 1/2), so the thumb enters the palm through the thenar eminence and the first web.
 *     The thumb's proximal, distal and tip patches are cut the same way (hs_split_patch_u): the
 *     same surface, meeting the collar's halves sample for sample.
 *   - The forearm (HsRig.forearm_length > 0) and the end dome are rigid patches.
 * Weights are 1 throughout (the profile loader requires it): the cuts are polynomial.
 * Collar shape constants: HS_COLLAR_SIDE_HANDLE shortens the ring's handle at its two side
 * points (the collar turns toward the lens corners there), HS_COLLAR_LEAN tilts row 1 out of the
 * palm across the lens.
 * Collar row 1 is rigid (HsRig.collar_rigid; the default): the thenar eminence and the first
 * web are flesh on the palm, which the thumb's metacarpal moves inside but does not carry. Row 1
 * is the rest pose's (the lens + a third of the chord to row 2 + the profile's bulge
 * HsRig.collar_handle + the lean), evaluated once by the host (host/model/palm.cpp, with
 * collar_rigid = 0) and fixed in the hand frame; only rows 2-3 (the thumb's ring and its handle:
 * G1 with the thumb) follow the thumb. A row 1 that followed the ring (the rule recomputed per
 * pose) swept the collar through the palm sheet whenever the thumb flexed across the palm (6 of
 * the 13 bundled gestures, 4 in 10 sampled poses; exact triangle-triangle tests,
 * tests/unit/test_thumb_base.cpp). When the ring swings far, row 1 can lie behind the lens
 * relative to row 2; the backward part of its handle along the chord from the lens to row 2 is
 * then mirrored forward (hs_collar_forward), so no v-curve leaves the lens away from the ring.
 * At rest the rigid row 1 is the rule's.
 */
#define HS_COLLAR_SIDE_HANDLE 0.6f
#define HS_COLLAR_LEAN 0.8f
HS_FN void hs_palm_sheet(HS_RIG const HsRig* rig, const HS_PRIVATE HsSkeleton* sk,
                         HS_GLOBAL float* out) {
  int k, i, j, m;
  HsVec3 web[HS_NUM_FINGERS + 1], web_handle[2][HS_NUM_FINGERS + 1];
  float ratio = rig->palm_handle_ratio;
  for (k = 0; k <= HS_NUM_FINGERS; ++k) web[k] = hs_hand_point(sk, rig->palm_web[k]);
  for (k = 0; k <= HS_NUM_FINGERS; ++k) {
    web_handle[0][k] = hs_hand_vector(sk, rig->palm_web_handle[0][k]);
    web_handle[1][k] = hs_hand_vector(sk, rig->palm_web_handle[1][k]);
  }
  /* The knuckle rings' side points move to the web points, their handles kept. */
  for (k = 0; k < HS_NUM_FINGERS; ++k) {
    HS_RIG const float* weight = rig->section_weight[hs_finger_chain(k)];
    HS_GLOBAL float* h = hs_patch(out, hs_knuckle_slot(k));
    for (i = 0; i < 4; i += 3) {
      HsVec3 w = web[k + (i == 3)];
      HsVec3 handle = hs_sub(hs_fetch_point(h, i, 1), hs_fetch_point(h, i, 0));
      hs_store_point(h, i, 0, w, weight[i]);
      hs_store_point(h, i, 1, hs_add(w, handle), weight[i]);
    }
    hs_reflect_bottom(hs_patch(out, hs_bottom_of(hs_knuckle_slot(k))), h, weight);
  }
  for (k = 0; k < HS_NUM_FINGERS; ++k) {
    HS_GLOBAL const float* h = hs_patch(out, hs_knuckle_slot(k));
    HS_GLOBAL const float* hb = hs_patch(out, hs_bottom_of(hs_knuckle_slot(k)));
    HS_GLOBAL float* back = hs_patch(out, HS_PALM_BACK + k);
    HS_GLOBAL float* front = hs_patch(out, HS_PALM_FRONT + k);
    for (i = 0; i < 4; ++i) {
      int wk = k + (i == 3);
      /* Dorsal: rows as on an upper patch. Palmar: the bottom ring (row j = 0 of the finger's
       * bottom patch in upper order is its stored row 3) and v reversed on store. Row 2: the
       * ring's handle scaled by the ratio (G1 across the ring); at a web point between two
       * fingers, the mean of the two neighbouring fingers' row-2 points there, so the handle
       * row has no notch: fixed at their rest positions on the back (host/model/palm.cpp),
       * following them on the palm side. The outer edges keep fixed handles. */
      HsVec3 ring = hs_fetch_point(h, i, 0), ring_b = hs_fetch_point(hb, i, 3);
      HsVec3 row2 = hs_palm_row2(h, hb, i, ratio, 0), row2_b = hs_palm_row2(h, hb, i, ratio, 1);
      if (i == 0 || i == 3) {
        row2 = hs_add(web[wk], web_handle[0][wk]);
        row2_b = hs_add(web[wk], web_handle[1][wk]);
      }
      if ((i == 0 || i == 3) && wk > 0 && wk < HS_NUM_FINGERS) {
        /* Palm side between two fingers: follow the two fingers' bottom rows as they bend
         * (their mean), or the web folds when one finger bends alone. */
        HS_GLOBAL const float* left = hs_patch(out, hs_knuckle_slot(wk - 1));
        HS_GLOBAL const float* left_b = hs_patch(out, hs_bottom_of(hs_knuckle_slot(wk - 1)));
        HS_GLOBAL const float* right = hs_patch(out, hs_knuckle_slot(wk));
        HS_GLOBAL const float* right_b = hs_patch(out, hs_bottom_of(hs_knuckle_slot(wk)));
        row2_b = hs_scale(hs_add(hs_palm_row2(left, left_b, 2, ratio, 1),
                                 hs_palm_row2(right, right_b, 1, ratio, 1)),
                          0.5f);
      }
      for (j = 0; j < 2; ++j) {
        hs_store_point(back, i, j, hs_hand_point(sk, rig->palm_rows[k][j][i]), 1.0f);
        hs_store_point(front, i, 3 - j, hs_hand_point(sk, rig->palm_rows[HS_NUM_FINGERS + k][j][i]),
                       1.0f);
      }
      hs_store_point(back, i, 2, row2, 1.0f);
      hs_store_point(back, i, 3, ring, 1.0f);
      hs_store_point(front, i, 1, row2_b, 1.0f);
      hs_store_point(front, i, 0, ring_b, 1.0f);
    }
  }
  /* Proximal palm row, forearm and end dome: rigid (written first: the collar reads them). */
  for (m = 0; m < HS_NUM_RIGID; ++m) {
    HS_GLOBAL float* patch = hs_patch(out, HS_PALM_PROX_BACK + m);
    for (i = 0; i < HS_CTRL_PER_PATCH; ++i)
      hs_store_point(patch, i / 4, i % 4, hs_hand_point(sk, rig->rigid[m][i]), 1.0f);
  }
  /* The thumb's collar: rows 2-3 the thumb metacarpal's end rows (the ball ring at the MCP) cut
   * at u = 1/2 into two halves (de Casteljau: the same curves), row 0 of each half the lens
   * (the radial sides of the proximal and distal index columns), row 1 its handle. */
  {
    HS_GLOBAL const float* tu = hs_patch(out, hs_chain_slot(HS_CHAIN_THUMB, hs_upper_patch(1)));
    HS_GLOBAL const float* tb = hs_patch(out, hs_chain_slot(HS_CHAIN_THUMB, hs_bottom_patch(1)));
    HsVec3 ring[4], ring_b[4], row2[4], row2_b[4];
    HsVec3 ring7[7], ring7_b[7], row27[7], row27_b[7];
    int h;
    for (i = 0; i < 4; ++i) {
      /* Row 2: the ring's handle, shortened at the two side points (still collinear with the
       * thumb's proximal row 1, so G1), where the collar turns toward the lens corners. */
      float lambda = (i == 0 || i == 3) ? HS_COLLAR_SIDE_HANDLE : 1.0f;
      ring[i] = hs_fetch_point(tu, i, 3);
      ring_b[i] = hs_fetch_point(tb, i, 0);
      row2[i] = hs_add(ring[i], hs_scale(hs_sub(hs_fetch_point(tu, i, 2), ring[i]), lambda));
      row2_b[i] = hs_add(ring_b[i], hs_scale(hs_sub(hs_fetch_point(tb, i, 1), ring_b[i]), lambda));
    }
    hs_split_cubic(ring, ring7);
    hs_split_cubic(ring_b, ring7_b);
    hs_split_cubic(row2, row27);
    hs_split_cubic(row2_b, row27_b);
    for (h = 0; h < 2; ++h) {
      HS_GLOBAL float* cu = hs_patch(out, hs_collar_upper(h));
      HS_GLOBAL float* cb = hs_patch(out, hs_bottom_of(hs_collar_upper(h)));
      HS_GLOBAL const float* back0 = hs_patch(out, h ? HS_PALM_BACK : HS_PALM_PROX_BACK);
      HS_GLOBAL const float* front0 = hs_patch(out, h ? HS_PALM_FRONT : HS_PALM_PROX_FRONT);
      for (i = 0; i < 4; ++i) {
        int col = 3 * h + i;
        HsVec3 lens = hs_fetch_point(back0, 0, i);
        HsVec3 lens_b = hs_fetch_point(front0, 0, 3 - i);
        /* The rest pose's rule: a third of the way from the lens to row 2, pushed out by the
         * profile's bulge (the same at the corners both halves share) and, inside the lens,
         * leaning out of the sheet across it. */
        HsVec3 row1 = hs_add(hs_add(lens, hs_scale(hs_sub(row27[col], lens), 1.0f / 3.0f)),
                             hs_hand_vector(sk, rig->collar_handle[0][col]));
        HsVec3 row1_b = hs_add(hs_add(lens_b, hs_scale(hs_sub(row27_b[col], lens_b), 1.0f / 3.0f)),
                               hs_hand_vector(sk, rig->collar_handle[1][col]));
        if (i == 1 || i == 2) {
          row1 = hs_add(row1, hs_scale(hs_sub(lens, hs_fetch_point(back0, 1, i)), HS_COLLAR_LEAN));
          row1_b = hs_add(
              row1_b, hs_scale(hs_sub(lens_b, hs_fetch_point(front0, 1, 3 - i)), HS_COLLAR_LEAN));
        }
        if (rig->collar_rigid != 0.0f) {
          /* Row 1 rigid: the rest pose's (the thenar's flesh stays on the palm while the thumb
           * moves rows 2-3), its handle kept pointing forward along the chord to row 2. */
          row1 = hs_collar_forward(lens, hs_hand_point(sk, rig->collar_row1[0][col]), row27[col]);
          row1_b =
              hs_collar_forward(lens_b, hs_hand_point(sk, rig->collar_row1[1][col]), row27_b[col]);
        }
        hs_store_point(cu, i, 0, lens, 1.0f);
        hs_store_point(cu, i, 1, row1, 1.0f);
        hs_store_point(cu, i, 2, row27[col], 1.0f);
        hs_store_point(cu, i, 3, ring7[col], 1.0f);
        hs_store_point(cb, i, 3, lens_b, 1.0f);
        hs_store_point(cb, i, 2, row1_b, 1.0f);
        hs_store_point(cb, i, 1, row27_b[col], 1.0f);
        hs_store_point(cb, i, 0, ring7_b[col], 1.0f);
      }
    }
  }
  /* The thumb's proximal and distal bones and tip cap, cut like the collar's ring (the two
   * halves meet the collar's halves sample for sample). */
  for (m = 0; m < HS_NUM_THUMB_CUTS; ++m) {
    HS_GLOBAL float* patch = hs_patch(out, hs_thumb_cut(m));
    hs_split_patch_u(patch, hs_patch(out, hs_thumb_half(m)), patch);
  }
}

#endif /* HANDSYNTH_KERNELS_HS_PALM_SHEET_H */
