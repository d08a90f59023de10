// SPDX-License-Identifier: GPL-3.0-or-later
// Ray traversal of the kd-tree: Havran's TA_B and the classic TA_A baseline.
//
// Both are templated on a Query (closest hit or any hit) that handles leaves, so the two
// queries share one traversal and both algorithms share one leaf rule:
//   bool Query::leaf(const Tree&, const Ray&, const KdNode&, float t_exit)
// tests the leaf's triangles and returns true when traversal may stop, and
//   bool Query::done() says whether the answer is final whatever remains unvisited.
#pragma once
#include <cmath>
#include <cstdint>

#include "kdtree.h"
#include "triangle.h"

namespace sl {

constexpr int kStackSize = 128;  // > the builder's hard depth limit (kHardDepthLimit) + 2

// Clip the ray to the scene box. Axes with d[k] = +-0 constrain only by containment, so no
// 0 * inf = NaN appears. The interval is widened by a few ulps so that a hit lying exactly on
// the box surface is never clipped away by rounding.
inline bool clip_to_box(const Ray& r, const Box& b, float& t0, float& t1) {
  float a = r.tmin, c = r.tmax;
  for (int k = 0; k < 3; ++k) {
    if (r.d[k] == 0.0f) {
      if (r.o[k] < b.lo[k] || r.o[k] > b.hi[k]) return false;
      continue;
    }
    float tn = (b.lo[k] - r.o[k]) * r.inv_d[k];
    float tf = (b.hi[k] - r.o[k]) * r.inv_d[k];
    if (tn > tf) {
      float s = tn;
      tn = tf;
      tf = s;
    }
    tn -= std::fabs(tn) * 1e-6f;
    tf += std::fabs(tf) * 1e-6f;
    if (tn > a) a = tn;
    if (tf < c) c = tf;
    if (!(a <= c)) return false;
  }
  t0 = a;
  t1 = c;
  return true;
}

// ---------------------------------------------------------------------------------------
// TA_B (Havran). A stack of points on the ray: each holds its signed distance t, its
// position, the far node to continue with, and the index of the previous exit point.
// The decision at an inner node compares the entry and exit positions with the split
// position: two comparisons, no division, and exact for origins lying in the plane.
struct TabPoint {
  float pos[3];
  float t;
  uint32_t node;  // the node to visit from here on; kNoNode ends the ray
  int32_t prev;
  uint32_t pad[2];  // 32 bytes: stack indexing becomes a shift
};
static_assert(sizeof(TabPoint) == 32, "TabPoint is indexed by shifting");

// The two other axes of k without a division: (1 << k) & 3 maps 0, 1, 2 to 1, 2, 0.
inline int next_axis(int k) { return (1 << k) & 3; }
constexpr uint32_t kNoNode = 0xffffffffu;

// Walks the subtree `start` over the segment [entry, exit]. Returns true when the query is
// finished. A ray lying inside a split plane belongs to both children: the right one is
// walked by a nested call over the same segment, then the walk goes on left (a ray can lie
// in at most one split plane per axis on its way down, so nesting stays shallow).
template <class Query>
inline bool ta_b_walk(const Tree& tree, const Ray& r, Query& q, uint32_t start, const TabPoint& entry,
                      const TabPoint& exit) {
  TabPoint stack[kStackSize];
  int en = 0, ex = 1;
  stack[en] = entry;
  stack[ex] = exit;
  stack[ex].node = kNoNode;
  stack[ex].prev = -1;

  const KdNode* nodes = tree.nodes.data();
  uint32_t current = start;
  while (current != kNoNode) {
    const KdNode* node = nodes + current;
    while (!node->is_leaf()) {
      const int k = node->axis();
      const float s = node->split;
      const float e = stack[en].pos[k], x = stack[ex].pos[k];
      uint32_t far_child;
      if (e <= s) {
        if (x < s) {  // entirely left
          node = node + 1;
          continue;
        }
        if (e == s) {
          if (x > s) {  // starts in the plane, heading right
            node = nodes + node->above_child();
            continue;
          }
          // Lies in the plane (e == x == s): right child by a nested walk, then left.
          ta_b_walk(tree, r, q, node->above_child(), stack[en], stack[ex]);
          if (q.done()) return true;
          node = node + 1;
          continue;
        }
        far_child = node->above_child();  // crosses, or ends in the plane: left, then right
        node = node + 1;
      } else {
        if (s < x) {  // entirely right
          node = nodes + node->above_child();
          continue;
        }
        far_child = uint32_t(node - nodes) + 1;  // crosses, or ends in the plane: right, then left
        node = nodes + node->above_child();
      }
      // Push the crossing point as the new exit; it must not overwrite the entry point.
      const float t = (s - r.o[k]) * r.inv_d[k];
      const int prev_exit = ex;
      ++ex;
      if (ex == en) ++ex;
      TabPoint& p = stack[ex];
      p.prev = prev_exit;
      p.t = t;
      p.node = far_child;
      const int k1 = next_axis(k), k2 = next_axis(k1);
      p.pos[k] = s;  // exact: later tests against this plane compare equal
      p.pos[k1] = r.o[k1] + t * r.d[k1];
      p.pos[k2] = r.o[k2] + t * r.d[k2];
    }
    if (q.leaf(tree, r, *node, stack[ex].t)) return true;
    en = ex;
    current = stack[ex].node;
    ex = stack[en].prev;
  }
  return false;
}

template <class Query>
inline void traverse_ta_b(const Tree& tree, const Ray& r, Query& q) {
  float a, b;
  if (tree.nodes.empty() || !clip_to_box(r, tree.bounds, a, b)) return;
  TabPoint entry, exit;
  entry.t = a;
  exit.t = b;
  for (int k = 0; k < 3; ++k) {
    entry.pos[k] = (a == 0.0f) ? r.o[k] : r.o[k] + a * r.d[k];
    exit.pos[k] = r.o[k] + b * r.d[k];
  }
  entry.node = exit.node = kNoNode;
  entry.prev = exit.prev = -1;
  ta_b_walk(tree, r, q, 0, entry, exit);
}

// ---------------------------------------------------------------------------------------
// TA_A (Jansen; Sung and Shirley), the baseline: signed distance to the plane with a
// precomputed reciprocal, near child from the side of the origin with pbrt's tie rule
// (an origin in the plane counts as below unless it heads up), then
//   near only if t < 0 or t > t_exit, far only if t < t_entry, else both.
// It is not repaired: with the origin in the plane t is +-0 and the near child gets the
// empty interval [t_entry, 0]; with d[k] = 0 as well, t = 0 * inf = NaN.
struct TaaEntry {
  uint32_t node;
  float t0, t1;
};

template <class Query>
inline void traverse_ta_a(const Tree& tree, const Ray& r, Query& q) {
  float t0, t1;
  if (tree.nodes.empty() || !clip_to_box(r, tree.bounds, t0, t1)) return;
  TaaEntry stack[kStackSize];
  int top = 0;
  const KdNode* nodes = tree.nodes.data();
  const KdNode* node = nodes;
  for (;;) {
    while (!node->is_leaf()) {
      const int k = node->axis();
      const float s = node->split;
      const float t = (s - r.o[k]) * r.inv_d[k];
      const bool below_first = (r.o[k] < s) || (r.o[k] == s && r.d[k] <= 0.0f);
      const KdNode* below = node + 1;
      const KdNode* above = nodes + node->above_child();
      const KdNode* near_child = below_first ? below : above;
      const KdNode* far_child = below_first ? above : below;
      if (t < 0.0f || t > t1) {
        node = near_child;
      } else if (t < t0) {
        node = far_child;
      } else {
        stack[top].node = uint32_t(far_child - nodes);
        stack[top].t0 = t;
        stack[top].t1 = t1;
        ++top;
        node = near_child;
        t1 = t;
      }
    }
    if (q.leaf(tree, r, *node, t1)) return;
    if (top == 0) return;
    --top;
    node = nodes + stack[top].node;
    t0 = stack[top].t0;
    t1 = stack[top].t1;
  }
}

// ---------------------------------------------------------------------------------------
// Queries. A leaf accepts any hit in [ray tmin, best so far], not only hits inside the leaf's
// own interval: a triangle clipped into a neighbour leaf by rounding is still found, and the
// traversal stops only once the best hit lies before the leaf's exit.
struct ClosestHit {
  float t = kInf;
  int32_t prim = -1;
  float u = 0.0f, v = 0.0f;
  float limit;  // tmax, shrinking to the best hit

  explicit ClosestHit(float tmax) : limit(tmax) {}

  bool leaf(const Tree& tree, const Ray& r, const KdNode& node, float t_exit) {
    LeafList list = tree.leaf_list(node);
    for (uint32_t i = 0; i < list.count; ++i) {
      const int32_t id = int32_t(list.ids[i]);
      TriangleHit h;
      if (intersect_triangle(r, tree.vertex(id, 0), tree.vertex(id, 1), tree.vertex(id, 2), r.tmin, limit, h)) {
        // Ties at equal t go to the lower id so the answer does not depend on leaf order.
        if (h.t < t || (h.t == t && id < prim)) {
          t = h.t;
          prim = id;
          u = h.u;
          v = h.v;
          limit = h.t;
        }
      }
    }
    return prim >= 0 && t <= t_exit;
  }
  bool done() const { return false; }  // a closer hit may still lie in another subtree
};

struct AnyHit {
  bool hit = false;
  bool leaf(const Tree& tree, const Ray& r, const KdNode& node, float) {
    LeafList list = tree.leaf_list(node);
    for (uint32_t i = 0; i < list.count; ++i) {
      const int32_t id = int32_t(list.ids[i]);
      TriangleHit h;
      if (intersect_triangle(r, tree.vertex(id, 0), tree.vertex(id, 1), tree.vertex(id, 2), r.tmin, r.tmax, h)) {
        hit = true;
        return true;
      }
    }
    return false;
  }
  bool done() const { return hit; }
};

template <class Query>
inline void traverse(const Tree& tree, const Ray& r, Query& q, int algorithm) {
  if (algorithm == SL_ALGORITHM_TA_A)
    traverse_ta_a(tree, r, q);
  else
    traverse_ta_b(tree, r, q);
}

}  // namespace sl
