// SPDX-License-Identifier: GPL-3.0-or-later
// Prototype (not used by the library): TA_B for packets of 4 closest-hit rays, SSE2 for the
// inner-node decisions. Each lane keeps its own entry and exit points and makes exactly the
// decision single-ray TA_B makes (same comparisons, same float operations for the crossing
// point), so every lane visits the same leaves in the same order and gets the same answer; the
// packet only shares the walk down the tree. Lanes that need opposite near/far orders at one
// node, or a lane lying inside a split plane, abort the packet: the caller then traces the
// four rays one by one.
#pragma once
#include <emmintrin.h>

#include "kdtree.h"
#include "traverse.h"

namespace proto4 {
using namespace sl;

struct alignas(16) Seg {  // SoA over the 4 lanes: entry (t, pos) and exit (t, pos)
  float et[4], ep[3][4], xt[4], xp[3][4];
};

struct alignas(16) Frame {
  uint32_t node;
  int mask;
  Seg seg;
};

static inline __m128 sel(__m128 m, __m128 a, __m128 b) { return _mm_or_ps(_mm_and_ps(m, a), _mm_andnot_ps(m, b)); }

// One triangle against the lanes in `mask`, all sharing kx, ky, kz: the same float operations
// as intersect_triangle, four lanes at a time. Lanes with an edge value of exactly zero go
// through the scalar test (its double fallback). Updates best/prim/limit like ClosestHit.
struct Lanes {
  alignas(16) float o[3][4], sx[4], sy[4], sz[4], tmin[4];
};

inline void tri4(const Lanes& L, const Ray* r, int kx, int ky, int kz, const float* p0, const float* p1,
                 const float* p2, int32_t id, int mask, float* best, int32_t* prim, float* limit) {
  const __m128 ox = _mm_load_ps(L.o[kx]), oy = _mm_load_ps(L.o[ky]), oz = _mm_load_ps(L.o[kz]);
  const __m128 sx = _mm_load_ps(L.sx), sy = _mm_load_ps(L.sy), sz = _mm_load_ps(L.sz);
  const __m128 ax0 = _mm_sub_ps(_mm_set1_ps(p0[kx]), ox), ay0 = _mm_sub_ps(_mm_set1_ps(p0[ky]), oy), az0 = _mm_sub_ps(_mm_set1_ps(p0[kz]), oz);
  const __m128 ax1 = _mm_sub_ps(_mm_set1_ps(p1[kx]), ox), ay1 = _mm_sub_ps(_mm_set1_ps(p1[ky]), oy), az1 = _mm_sub_ps(_mm_set1_ps(p1[kz]), oz);
  const __m128 ax2 = _mm_sub_ps(_mm_set1_ps(p2[kx]), ox), ay2 = _mm_sub_ps(_mm_set1_ps(p2[ky]), oy), az2 = _mm_sub_ps(_mm_set1_ps(p2[kz]), oz);
  const __m128 Ax = _mm_sub_ps(ax0, _mm_mul_ps(sx, az0)), Ay = _mm_sub_ps(ay0, _mm_mul_ps(sy, az0));
  const __m128 Bx = _mm_sub_ps(ax1, _mm_mul_ps(sx, az1)), By = _mm_sub_ps(ay1, _mm_mul_ps(sy, az1));
  const __m128 Cx = _mm_sub_ps(ax2, _mm_mul_ps(sx, az2)), Cy = _mm_sub_ps(ay2, _mm_mul_ps(sy, az2));
  const __m128 U = _mm_sub_ps(_mm_mul_ps(Cx, By), _mm_mul_ps(Cy, Bx));
  const __m128 V = _mm_sub_ps(_mm_mul_ps(Ax, Cy), _mm_mul_ps(Ay, Cx));
  const __m128 W = _mm_sub_ps(_mm_mul_ps(Bx, Ay), _mm_mul_ps(By, Ax));
  const __m128 z = _mm_setzero_ps();
  const int zero = _mm_movemask_ps(_mm_or_ps(_mm_or_ps(_mm_cmpeq_ps(U, z), _mm_cmpeq_ps(V, z)), _mm_cmpeq_ps(W, z))) & mask;
  const __m128 neg = _mm_or_ps(_mm_or_ps(_mm_cmplt_ps(U, z), _mm_cmplt_ps(V, z)), _mm_cmplt_ps(W, z));
  const __m128 pos = _mm_or_ps(_mm_or_ps(_mm_cmpgt_ps(U, z), _mm_cmpgt_ps(V, z)), _mm_cmpgt_ps(W, z));
  const __m128 det = _mm_add_ps(_mm_add_ps(U, V), W);
  const __m128 T = _mm_add_ps(_mm_add_ps(_mm_mul_ps(U, _mm_mul_ps(sz, az0)), _mm_mul_ps(V, _mm_mul_ps(sz, az1))),
                              _mm_mul_ps(W, _mm_mul_ps(sz, az2)));
  const __m128 t = _mm_div_ps(T, det);
  const __m128 finite = _mm_cmpeq_ps(_mm_sub_ps(det, det), z);
  const __m128 ok = _mm_andnot_ps(_mm_and_ps(neg, pos),
                                  _mm_and_ps(_mm_and_ps(finite, _mm_cmpneq_ps(det, z)),
                                             _mm_and_ps(_mm_cmpge_ps(t, _mm_load_ps(L.tmin)), _mm_cmple_ps(t, _mm_loadu_ps(limit)))));
  int hits = _mm_movemask_ps(ok) & mask & ~zero;
  alignas(16) float tt[4];
  _mm_store_ps(tt, t);
  for (int l = 0; l < 4; ++l) {
    float th;
    if (zero & (1 << l)) {  // exact zero edge: the scalar test with its double recomputation
      TriangleHit h;
      if (!intersect_triangle(r[l], p0, p1, p2, r[l].tmin, limit[l], h)) continue;
      th = h.t;
    } else if (hits & (1 << l)) {
      th = tt[l];
    } else {
      continue;
    }
    if (th < best[l] || (th == best[l] && id < prim[l])) { best[l] = th; prim[l] = id; limit[l] = th; }
  }
}

// Returns false when the packet must be traced ray by ray.
inline bool closest4(const Tree& tree, const Ray* r, float* t_out, int32_t* prim_out) {
  Lanes lanes;
  const bool same_axes = r[0].kz == r[1].kz && r[0].kz == r[2].kz && r[0].kz == r[3].kz && r[0].kx == r[1].kx &&
                         r[0].kx == r[2].kx && r[0].kx == r[3].kx;
  for (int l = 0; l < 4; ++l) {
    for (int k = 0; k < 3; ++k) lanes.o[k][l] = r[l].o[k];
    lanes.sx[l] = r[l].sx; lanes.sy[l] = r[l].sy; lanes.sz[l] = r[l].sz; lanes.tmin[l] = r[l].tmin;
  }
  float limit[4], best[4];
  int32_t prim[4];
  alignas(16) float o[3][4], d[3][4], inv[3][4];
  Seg seg;
  int active = 0;
  for (int l = 0; l < 4; ++l) {
    best[l] = kInf;
    prim[l] = -1;
    limit[l] = r[l].tmax;
    for (int k = 0; k < 3; ++k) { o[k][l] = r[l].o[k]; d[k][l] = r[l].d[k]; inv[k][l] = r[l].inv_d[k]; }
    float a, b;
    if (tree.nodes.empty() || !clip_to_box(r[l], tree.bounds, a, b)) {
      seg.et[l] = seg.xt[l] = 0.0f;
      for (int k = 0; k < 3; ++k) seg.ep[k][l] = seg.xp[k][l] = 0.0f;
      continue;
    }
    active |= 1 << l;
    seg.et[l] = a;
    seg.xt[l] = b;
    for (int k = 0; k < 3; ++k) {
      seg.ep[k][l] = (a == 0.0f) ? r[l].o[k] : r[l].o[k] + a * r[l].d[k];
      seg.xp[k][l] = r[l].o[k] + b * r[l].d[k];
    }
  }
  Frame stack[kStackSize];
  int top = 0;
  const KdNode* nodes = tree.nodes.data();
  static const int next1[3] = {1, 2, 0}, next2[3] = {2, 0, 1};
  uint32_t current = 0;
  int mask = active;
  while (mask) {
    const KdNode* node = nodes + current;
    while (!node->is_leaf()) {
      const int k = node->axis();
      const float s = node->split;
      const __m128 S = _mm_set1_ps(s);
      const __m128 e = _mm_load_ps(seg.ep[k]), x = _mm_load_ps(seg.xp[k]);
      const __m128 le_e = _mm_cmple_ps(e, S), eq_e = _mm_cmpeq_ps(e, S);
      const __m128 lt_x = _mm_cmplt_ps(x, S), gt_x = _mm_cmpgt_ps(x, S);
      const int L = _mm_movemask_ps(_mm_and_ps(le_e, lt_x)) & mask;
      const int plane_right = _mm_movemask_ps(_mm_and_ps(eq_e, gt_x)) & mask;
      const int in_plane = _mm_movemask_ps(_mm_andnot_ps(_mm_or_ps(lt_x, gt_x), eq_e)) & mask;
      const int LR = _mm_movemask_ps(_mm_andnot_ps(_mm_or_ps(lt_x, eq_e), le_e)) & mask;
      const int R = (_mm_movemask_ps(_mm_andnot_ps(le_e, gt_x)) & mask) | plane_right;
      const int RL = _mm_movemask_ps(_mm_andnot_ps(_mm_or_ps(le_e, gt_x), _mm_castsi128_ps(_mm_set1_epi32(-1)))) & mask;
      if (in_plane || (LR && RL)) return false;
      const uint32_t left = uint32_t(node - nodes) + 1, right = node->above_child();
      const int cross = LR | RL;
      const bool left_first = !RL;  // crossing lanes decide the order; otherwise left first
      const int need_left = L | LR | RL, need_right = R | LR | RL;
      if (!(need_left & mask) || !(need_right & mask)) {  // one child for every lane
        node = nodes + ((need_left & mask) ? left : right);
        continue;
      }
      // crossing points of the crossing lanes: the exit of the near part, the entry of the far
      alignas(16) float ct[4], cp[3][4];
      const __m128 t = _mm_mul_ps(_mm_sub_ps(S, _mm_load_ps(o[k])), _mm_load_ps(inv[k]));
      _mm_store_ps(ct, t);
      const int k1 = next1[k], k2 = next2[k];
      _mm_store_ps(cp[k], S);
      _mm_store_ps(cp[k1], _mm_add_ps(_mm_load_ps(o[k1]), _mm_mul_ps(t, _mm_load_ps(d[k1]))));
      _mm_store_ps(cp[k2], _mm_add_ps(_mm_load_ps(o[k2]), _mm_mul_ps(t, _mm_load_ps(d[k2]))));
      const __m128 cm = _mm_castsi128_ps(_mm_set_epi32(cross & 8 ? -1 : 0, cross & 4 ? -1 : 0, cross & 2 ? -1 : 0, cross & 1 ? -1 : 0));
      Frame& f = stack[top++];
      f.node = left_first ? right : left;
      f.mask = left_first ? need_right & mask : need_left & mask;
      f.seg = seg;
      _mm_store_ps(f.seg.et, sel(cm, t, _mm_load_ps(seg.et)));
      for (int a = 0; a < 3; ++a) _mm_store_ps(f.seg.ep[a], sel(cm, _mm_load_ps(cp[a]), _mm_load_ps(seg.ep[a])));
      _mm_store_ps(seg.xt, sel(cm, t, _mm_load_ps(seg.xt)));
      for (int a = 0; a < 3; ++a) _mm_store_ps(seg.xp[a], sel(cm, _mm_load_ps(cp[a]), _mm_load_ps(seg.xp[a])));
      mask = left_first ? need_left & mask : need_right & mask;
      node = nodes + (left_first ? left : right);
    }
    // leaf: each lane as ClosestHit::leaf does
    LeafList list = tree.leaf_list(*node);
    if (same_axes && (mask & (mask - 1))) {  // two or more lanes: one triangle against all of them
      for (uint32_t i = 0; i < list.count; ++i) {
        const int32_t id = int32_t(list.ids[i]);
        tri4(lanes, r, r[0].kx, r[0].ky, r[0].kz, tree.vertex(id, 0), tree.vertex(id, 1), tree.vertex(id, 2), id, mask,
             best, prim, limit);
      }
      for (int l = 0; l < 4; ++l)
        if ((mask & (1 << l)) && prim[l] >= 0 && best[l] <= seg.xt[l]) active &= ~(1 << l);
    } else for (int l = 0; l < 4; ++l) {
      if (!(mask & (1 << l))) continue;
      for (uint32_t i = 0; i < list.count; ++i) {
        const int32_t id = int32_t(list.ids[i]);
        TriangleHit h;
        if (intersect_triangle(r[l], tree.vertex(id, 0), tree.vertex(id, 1), tree.vertex(id, 2), r[l].tmin, limit[l], h)) {
          if (h.t < best[l] || (h.t == best[l] && id < prim[l])) { best[l] = h.t; prim[l] = id; limit[l] = h.t; }
        }
      }
      if (prim[l] >= 0 && best[l] <= seg.xt[l]) active &= ~(1 << l);
    }
    mask = 0;
    while (top > 0) {
      Frame& f = stack[--top];
      if (f.mask & active) {
        mask = f.mask & active;
        current = f.node;
        seg = f.seg;
        break;
      }
    }
  }
  for (int l = 0; l < 4; ++l) { t_out[l] = best[l]; prim_out[l] = prim[l]; }
  return true;
}
}  // namespace proto4
