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
#include <type_traits>
#include <utility>

#include "kdtree.h"
#include "leaf_filter.h"
#include "triangle.h"

namespace sl {

constexpr int kStackSize = 128;  // TA_A: > the builder's hard depth limit (100) + 2

// What a TA_B inner-node step did, for a query that counts them (bench/profile/probe.cpp):
// one that has `void step(TabStep)` is told of every step; the library's queries have none,
// and for them the walk compiles to the same instructions as without it.
enum class TabStep { kOneSide, kCrossing, kInPlane };
template <class Query, class = void>
struct CountsSteps : std::false_type {};
template <class Query>
struct CountsSteps<Query, std::void_t<decltype(std::declval<Query&>().step(TabStep::kOneSide))>> : std::true_type {};
template <class Query>
inline void note_step(Query& q, TabStep what) {
  if constexpr (CountsSteps<Query>::value) q.step(what);
}

// Clip the ray to the scene box. Axes with d[k] = +-0 constrain only by containment, so no
// 0 * inf = NaN appears. The interval is widened by a few ulps so that a hit lying exactly on
// the box surface is never clipped away by rounding. Three axes at once, without branches;
// t0 and t1 are folded in axis order, so they are the values an axis-by-axis loop gives.
inline bool clip_to_box(const Ray& r, const Box4& b, float& t0, float& t1) {
  const Int4 still = r.d4 == Float4{};  // lane 3 too, where o, lo and hi are all 0
  if (lane_mask(still & ((r.o4 < b.lo) | (r.o4 > b.hi)))) return false;
  const Float4 tn = (b.lo - r.o4) * r.inv_d4, tf = (b.hi - r.o4) * r.inv_d4;
  const Int4 swap = tn > tf;
  Float4 t_near = select_lanes(swap, tf, tn), t_far = select_lanes(swap, tn, tf);
  t_near -= fabs_lanes(t_near) * splat(1e-6f);
  t_far += fabs_lanes(t_far) * splat(1e-6f);
  t_near = select_lanes(still, splat(-kInf), t_near);  // no bound from a still axis (NaN is none either)
  t_far = select_lanes(still, splat(kInf), t_far);
  const float a = max_f(max_f(max_f(r.tmin, t_near[0]), t_near[1]), t_near[2]);
  const float c = min_f(min_f(min_f(r.tmax, t_far[0]), t_far[1]), t_far[2]);
  if (!(a <= c)) return false;
  t0 = a;
  t1 = c;
  return true;
}

// ---------------------------------------------------------------------------------------
// TA_B (Havran). A stack of points on the ray: each holds its position, its signed distance
// t, the far node to continue with, and the index of the previous exit point. At an inner
// node the entry and exit positions are compared with the split position; no division, and a
// crossing point gets its coordinate on the split axis set to the split exactly.
//
// Each point is kept as the box [lo, hi] around its computed position o + t d that holds the
// exact position despite rounding. A point whose box contains the plane may truly lie on
// either side, so it counts as "in the plane", and a segment touching the plane visits both
// children (comparing box ends keeps the test at two comparisons on the common paths):
//   both ends left of the plane    -> left child only
//   both ends right of the plane   -> right child only
//   otherwise, d[k] != 0           -> both, in the order of d[k]'s sign, split at the crossing
//   otherwise, d[k] = 0            -> the segment lies in the plane: both, by a nested walk
// This is what makes TA_B exact: a ray aimed at a vertex that lies on a split plane, or an
// origin lying in a split plane, finds every triangle that touches the plane from either
// side, without the builder listing such triangles on both sides. Away from planes the
// decision is Havran's two comparisons.
struct TabPoint {
  Float4 lo, hi;  // the computed position widened by its rounding bound, per axis (x, y, z, -)
  float t;
  uint32_t node;       // the node to visit from here on; kNoNode ends the ray
  int32_t prev;
};

constexpr uint32_t kNoNode = 0xffffffffu;

// o + t d carries at most ~5 float roundings relative to |o| + |t d| (t itself is computed
// from a subtraction and a reciprocal); 2^-21 = 8 units in the last place leaves a margin.
constexpr float kPointError = 1.0f / (1 << 21);
// Along an axis with d[k] = +-0 the position is o[k] exactly, so its box has no width there:
// a ray parallel to a plane is then on one side of it, or in it, at both ends alike.
// All three axes at once: four-wide, but the same float operations as one axis at a time.
inline void set_point(TabPoint& p, const Ray& r, float t) {
  const float err = kPointError * (r.max_abs_o + std::fabs(t) * r.max_abs_d);
  const Float4 pos = r.o4 + t * r.d4;
  const Float4 width = err * r.moving4;
  p.lo = pos - width;
  p.hi = pos + width;
}

// Stack use is bounded: the live points of a walk are its entry and the exit chain, at most
// one per level below its start node, and a nested walk (a segment in a plane) starts just
// above them with its two end points, so a ray uses at most depth + 2 * nesting + 2 slots,
// below 3 * 100 (the builder's hard depth limit) + 8.
constexpr int kTabStackSize = 3 * 100 + 8;

template <class Query>
bool ta_b_walk_in_plane(const Tree& tree, const Ray& r, Query& q, uint32_t start, TabPoint* stack,
                        TabPoint* entry, TabPoint* exit);

// Walks the subtree `start` over the segment stack[base] -> stack[base + 1], using slots from
// `base` up. Returns true when its last leaf said the query may stop. E and X point at the
// current segment's entry and exit.
template <class Query>
inline bool ta_b_walk(const Tree& tree, const Ray& r, Query& q, uint32_t start, TabPoint* stack, int base) {
  TabPoint* E = stack + base;
  TabPoint* X = stack + base + 1;
  X->node = kNoNode;
  X->prev = -1;

  const KdNode* nodes = tree.nodes.data();
  uint32_t current = start;
  while (current != kNoNode) {
    const KdNode* node = nodes + current;
    while (!node->is_leaf()) {
      const int k = node->axis();
      const float s = node->split;
      if (X->hi[k] < s) {
        if (E->hi[k] < s) {          // entirely left
          note_step(q, TabStep::kOneSide);
          node = node->below(nodes);
          continue;
        }
      } else if (X->lo[k] > s) {
        if (E->lo[k] > s) {          // entirely right
          note_step(q, TabStep::kOneSide);
          node = node->above(nodes);
          continue;
        }
      }
      if (r.d[k] == 0.0f) {
        note_step(q, TabStep::kInPlane);
        // Not on one side with d[k] = 0 (where both ends sit exactly at o[k]): the segment
        // lies in the plane. The right child by a nested walk over the same segment, then
        // the left child.
        if (ta_b_walk_in_plane(tree, r, q, uint32_t(node->above(nodes) - nodes), stack, E, X)) return true;
        node = node->below(nodes);
        continue;
      }
      note_step(q, TabStep::kCrossing);
      // It crosses or touches the plane: the side it comes from is given by the direction,
      // not by the rounding boxes, which may both straddle the plane (an end far along the
      // ray has a wide box); the crossing t, kept on the segment, then gives each child its
      // part, possibly a single point.
      const bool left_first = r.d[k] > 0.0f;
      const uint32_t left = uint32_t(node->below(nodes) - nodes), right = uint32_t(node->above(nodes) - nodes);
      const uint32_t near_child = left_first ? left : right, far_child = left_first ? right : left;
      // Push the crossing point as the new exit; it must not overwrite the entry point.
      // t is kept on the segment: with an end within rounding of the plane it may not be.
      float t = (s - r.o[k]) * r.inv_d[k];
      if (!(t >= E->t)) t = E->t;
      if (!(t <= X->t)) t = X->t;
      TabPoint* p = X + 1;
      if (p == E) ++p;
      p->prev = int32_t(X - stack);
      p->t = t;
      p->node = far_child;
      set_point(*p, r, t);
      p->lo[k] = p->hi[k] = s;  // exact: the crossing lies in the plane
      X = p;
      node = nodes + near_child;
    }
    if (q.leaf(tree, r, *node, X->t)) return true;
    E = X;
    current = X->node;
    if (current != kNoNode) X = stack + X->prev;
  }
  return false;
}

// The nested walk of a segment lying in a split plane, out of line: it is rare, and inlined
// its recursion kept registers saved around the common path. Live slots are the entry and the
// exit chain from the exit, all at or below the higher of the two, so it starts above them.
template <class Query>
__attribute__((noinline)) bool ta_b_walk_in_plane(const Tree& tree, const Ray& r, Query& q, uint32_t start,
                                                  TabPoint* stack, TabPoint* entry, TabPoint* exit) {
  TabPoint* base = (entry > exit ? entry : exit) + 1;
  base[0] = *entry;
  base[1] = *exit;
  ta_b_walk(tree, r, q, start, stack, int(base - stack));
  return q.done();
}

template <class Query>
inline void traverse_ta_b(const Tree& tree, const Ray& r, Query& q) {
  float a, b;
  if (tree.nodes.empty() || !clip_to_box(r, tree.bounds4, a, b)) return;
  TabPoint stack[kTabStackSize];
  TabPoint& entry = stack[0];
  TabPoint& exit = stack[1];
  entry.t = a;
  exit.t = b;
  set_point(entry, r, a);
  set_point(exit, r, b);
  entry.node = kNoNode;
  entry.prev = -1;
  ta_b_walk(tree, r, q, Tree::kRoot, stack, 0);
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

// kDivide: a division at every node instead of the reciprocal, as the seed's TA_A ran; only the
// probe's ta_a_div uses it (bench/profile/probe.cpp), to test whether that division explains
// the seed's TA_B / TA_A ratio (on current CPUs it does not: bench/README.md).
template <bool kDivide = false, class Query>
inline void traverse_ta_a(const Tree& tree, const Ray& r, Query& q) {
  float t0, t1;
  if (tree.nodes.empty() || !clip_to_box(r, tree.bounds4, t0, t1)) return;
  TaaEntry stack[kStackSize];
  int top = 0;
  const KdNode* nodes = tree.nodes.data();
  const KdNode* node = nodes + Tree::kRoot;
  for (;;) {
    while (!node->is_leaf()) {
      const int k = node->axis();
      const float s = node->split;
      const float t = kDivide ? (s - r.o[k]) / r.d[k] : (s - r.o[k]) * r.inv_d[k];
      const bool below_first = (r.o[k] < s) || (r.o[k] == s && r.d[k] <= 0.0f);
      const KdNode* below = node->below(nodes);
      const KdNode* above = node->above(nodes);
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

// The last eight triangles a ray tested (a mailbox, after Amanatides and Woo). A triangle that
// straddles split planes sits in several leaves, and a ray walking through them tested it
// again with the same result: a repeat cannot change an answer (the limit only shrinks, and a
// hit is already kept), so it is skipped. Repeats were 8 to 20 % of the tests on balls and
// grass, most of them the expensive ones (a shadow ray's own triangle passes the edge test in
// every leaf it is in), 2 to 3 % on room. Callgrind: -17 % instructions per ray on grass
// camera rays, -8 % on balls shadow rays, +1 to 2 % on room and city, where repeats are rare
// (marking the triangles that are in several leaves, to look only at those, saved nothing).
// Eight since the leaves grew to about six triangles (intersection cost 0.4): -3 to -4.5 % of
// the instructions on balls and grass camera rays, +0 to +3 % in time (in-process A/B);
// sixteen was no faster than eight.
struct RecentTriangles {
  union {
    Int4 lanes[2] = {Int4{-1, -1, -1, -1}, Int4{-1, -1, -1, -1}};
    int32_t ids[8];
  };
  unsigned next = 0;
  // True when `id` was tested just before; else remembers it.
  bool seen(int32_t id) {
    const Int4 x = Int4{id, id, id, id};
    if (lane_mask((lanes[0] == x) | (lanes[1] == x))) return true;
    ids[next] = id;
    next = (next + 1) & 7u;
    return false;
  }
};

// The two ways a query (below) tests one triangle: the whole test, or the rest of it after an
// edge test made elsewhere, by a packet for this lane (packet.h, with one plane for the lanes)
// or by a single ray's four-wide look at its leaf (leaf_filter.h). Each hands
// the result to Query::consider(id, hit_test); the hit must lie in [tmin, Query::upper(r)], and
// Query::kNeedsT says whether the query reads the hit's t (an any-hit query does not).
template <class Query>
struct TriangleTests {
  template <bool kExact = false>
  bool test(const Tree& tree, const Ray& r, int32_t id) {
    Query& q = static_cast<Query&>(*this);
    return q.consider(id, [&](TriangleHit& h) {
      return intersect_triangle<Query::kNeedsT, kExact>(r, tree.vertex(id, 0), tree.vertex(id, 1), tree.vertex(id, 2),
                                                        r.tmin, q.upper(r), h);
    });
  }
  // A leaf's triangle as for_each_candidate hands it on: from its edge values where the
  // four-wide look made them, else the whole test.
  template <bool kExact>
  bool test(const Tree& tree, const Ray& r, int32_t id, const EdgeValues* e) {
    return e ? test(tree, r, id, *e, nullptr) : test<kExact>(tree, r, id);
  }
  // A leaf's triangles for one ray, until one answers the query (true). The ray's exact_edges
  // is a template argument from here on, so that the common path's code is the float test's
  // alone, with one test per leaf; the exact leaves are out of line.
  __attribute__((always_inline)) bool test_leaf(const Tree& tree, const Ray& r, const KdNode& node) {
    if (r.exact_edges) return test_leaf_exact(tree, r, node);
    return test_leaf_as<false>(tree, r, node);
  }
  template <bool kExact>
  __attribute__((always_inline)) bool test_leaf_as(const Tree& tree, const Ray& r, const KdNode& node) {
    return for_each_candidate<kExact>(tree, r, tree.leaf_list(node),
                                      [&](int32_t id, const EdgeValues* e) { return test<kExact>(tree, r, id, e); });
  }
  __attribute__((noinline)) bool test_leaf_exact(const Tree& tree, const Ray& r, const KdNode& node) {
    return test_leaf_as<true>(tree, r, node);
  }
  bool test(const Tree& tree, const Ray& r, int32_t id, const EdgeValues& e, LazyPlane* shared) {
    Query& q = static_cast<Query&>(*this);
    return q.consider(id, [&](TriangleHit& h) {
      return hit_after_edges<Query::kNeedsT>(r, tree.vertex(id, 0), tree.vertex(id, 1), tree.vertex(id, 2), e, r.tmin,
                                             q.upper(r), h, shared);
    });
  }
};

struct ClosestHit : TriangleTests<ClosestHit> {
  static constexpr bool kNeedsT = true;
  float t = kInf;       // in the ray's scaled units, for ordering and pruning
  float t_user = kInf;  // the same hit in the caller's units, for the answer
  int32_t prim = -1;
  float u = 0.0f, v = 0.0f;
  float limit = kInf;  // tmax, shrinking to the best hit
  CallerOrder caller_before;  // the tree's (set_tree)
  RecentTriangles recent;

  ClosestHit() = default;
  explicit ClosestHit(float tmax) : limit(tmax) {}
  void set_limit(float tmax) { limit = tmax; }  // in the ray's scaled units, as every t inside
  void set_tree(const Tree& tree) { caller_before = tree.caller_order(); }

  __attribute__((always_inline)) bool leaf(const Tree& tree, const Ray& r, const KdNode& node, float t_exit) {
    test_leaf(tree, r, node);
    return finished(t_exit);
  }
  float upper(const Ray&) const { return limit; }
  // One triangle (TriangleTests). False: a closer hit may still come.
  template <class HitTest>
  bool consider(int32_t id, HitTest hit_test) {
    if (recent.seen(id)) return false;
    TriangleHit h;
    if (hit_test(h)) take(id, h);
    return false;
  }
  // A hit of triangle `id` in [tmin, limit]: kept if it is the closest so far.
  void take(int32_t id, const TriangleHit& h) {
    // Ties at equal t go to the lower id, so the answer does not depend on the order of a
    // leaf's list or of the leaves before the hit's. Not across a leaf's exit: the walk stops at
    // a hit with t <= t_exit (finished), and a tie lying exactly on that boundary, in the next
    // leaf, is not looked at. Stopping only at t < t_exit would find it, at an extra leaf for
    // every ray whose hit lies on its leaf's boundary (floors in split planes): 0.965x to
    // 1.005x the speed on five sets of city, room and balls (lib_ab). It changed no answer on
    // 48 of the bench's ray sets; the tie met 1 of 50,176 random rays on room-97k between two
    // trees built with different costs.
    if (h.t < t || (h.t == t && caller_before(id, prim))) {
      t = h.t;
      t_user = h.t_user;
      prim = id;
      u = h.u;
      v = h.v;
      limit = h.t;
    }
  }
  bool finished(float t_exit) const { return prim >= 0 && t <= t_exit; }
  bool done() const { return false; }  // a closer hit may still lie in another subtree
};

struct AnyHit : TriangleTests<AnyHit> {
  static constexpr bool kNeedsT = false;
  bool hit = false;
  RecentTriangles recent;
  void set_limit(float) {}  // the ray's own tmax bounds the test
  void set_tree(const Tree&) {}  // any hit will do, whatever its id
  __attribute__((always_inline)) bool leaf(const Tree& tree, const Ray& r, const KdNode& node, float) {
    return test_leaf(tree, r, node);
  }
  float upper(const Ray& r) const { return r.tmax; }
  template <class HitTest>
  bool consider(int32_t id, HitTest hit_test) {
    if (recent.seen(id)) return false;  // it missed before (else the walk had stopped)
    TriangleHit h;
    hit = hit_test(h);
    return hit;
  }
  bool finished(float) const { return hit; }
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
