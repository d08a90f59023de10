// SPDX-License-Identifier: GPL-3.0-or-later
// TA_B for packets of four coherent rays: camera rays, shadow rays from neighbouring receivers.
//
// The four rays walk the tree together, but each lane keeps its own TA_B state: exactly the
// values the single-ray walk (traverse.h) computes for that ray, its entry and exit points
// with their rounding boxes and its crossing points, made by the same float operations. At an
// inner node each lane is left only, right only or both, decided as in the single-ray walk;
// the packet goes into a child when some lane needs it, and a lane mask says which lanes are
// live in each subtree. So every lane visits exactly the leaves its own walk would, in the same
// order, over the same segments, and its answer is the same bit for bit. What the packet
// shares is the node fetches and decisions, and a triangle's first rejection test, done for
// the four lanes at once.
//
// Rays form a packet only if they agree on the near child at every node and on the triangle
// test's shear axes: no direction component is zero (a ray lying in a plane needs the
// single-ray walk's nested walk), every axis has one sign in all lanes, and the dominant axis
// is the same. Their origins must also lie close together, or they would share little.
#pragma once
#include <cmath>
#include <cstdint>

#include "traverse.h"

namespace sl {

struct RayPacket {
  Ray ray[4];                   // each set up by setup_ray
  Float4 o[3], d[3], inv_d[3];  // per axis, lane i from ray[i]
  Float4 max_abs_o, max_abs_d;
  Float4 ox, oy, oz, sx, sy;    // the origin in the shear's axes (kx, ky, kz) and the shear
  int kx, ky, kz;
  bool left_first[3];           // d[k] > 0 in every lane: the left child is the near one
};

// True when the four rays in p.ray can travel as a packet (then fills the rest of p): see the
// conditions at the top. `spread` bounds how far apart the origins may be, per axis.
inline bool make_packet(RayPacket& p, float spread) {
  const Ray* r = p.ray;
  for (int k = 0; k < 3; ++k) {
    const bool positive = r[0].d[k] > 0.0f;
    for (int i = 0; i < 4; ++i) {
      if (r[i].d[k] == 0.0f || (r[i].d[k] > 0.0f) != positive) return false;
      if (!(std::fabs(r[i].o[k] - r[0].o[k]) <= spread)) return false;
    }
    p.left_first[k] = positive;
  }
  for (int i = 1; i < 4; ++i)
    if (r[i].kz != r[0].kz) return false;  // kx and ky follow from kz and the sign of d[kz]
  p.kx = r[0].kx;
  p.ky = r[0].ky;
  p.kz = r[0].kz;
  auto lanes = [&](auto field) { return Float4{field(r[0]), field(r[1]), field(r[2]), field(r[3])}; };
  for (int k = 0; k < 3; ++k) {
    p.o[k] = lanes([k](const Ray& x) { return x.o[k]; });
    p.d[k] = lanes([k](const Ray& x) { return x.d[k]; });
    p.inv_d[k] = lanes([k](const Ray& x) { return x.inv_d[k]; });
  }
  p.max_abs_o = lanes([](const Ray& x) { return x.max_abs_o; });
  p.max_abs_d = lanes([](const Ray& x) { return x.max_abs_d; });
  p.ox = p.o[p.kx];
  p.oy = p.o[p.ky];
  p.oz = p.o[p.kz];
  p.sx = lanes([](const Ray& x) { return x.sx; });
  p.sy = lanes([](const Ray& x) { return x.sy; });
  return true;
}

// intersect_triangle's first rejection for the four lanes: bit i is clear only where lane i's
// edge functions have opposite signs, so intersect_triangle would return false at once. The
// lanes compute the scalar expressions, so a set bit is decided by intersect_triangle itself.
inline unsigned may_hit4(const RayPacket& p, const float* p0, const float* p1, const float* p2) {
  const int kx = p.kx, ky = p.ky, kz = p.kz;
  const Float4 az0 = splat(p0[kz]) - p.oz, az1 = splat(p1[kz]) - p.oz, az2 = splat(p2[kz]) - p.oz;
  const Float4 Ax = (splat(p0[kx]) - p.ox) - p.sx * az0, Ay = (splat(p0[ky]) - p.oy) - p.sy * az0;
  const Float4 Bx = (splat(p1[kx]) - p.ox) - p.sx * az1, By = (splat(p1[ky]) - p.oy) - p.sy * az1;
  const Float4 Cx = (splat(p2[kx]) - p.ox) - p.sx * az2, Cy = (splat(p2[ky]) - p.oy) - p.sy * az2;
  const Float4 U = Cx * By - Cy * Bx;
  const Float4 V = Ax * Cy - Ay * Cx;
  const Float4 W = Bx * Ay - By * Ax;
  const Float4 zero{};
  return ~lane_mask((min4(U, min4(V, W)) < zero) & (max4(U, max4(V, W)) > zero)) & 15u;
}

// A point of the packet walk: lane i is the single-ray walk's TabPoint for ray i.
struct PacketPoint {
  Float4 lo[3], hi[3];  // per axis: the rounding box of each lane's position
  Float4 t;
  uint32_t node;        // the far child to visit from here on; kNoNode ends the walk
  unsigned mask;        // the lanes live on the segment from here to `prev`
  int32_t prev;
};

// set_point for four lanes (a packet has no zero direction component, so moving is 1).
inline void set_point4(PacketPoint& p, const RayPacket& r, Float4 t) {
  const Float4 err = kPointError * (r.max_abs_o + fabs4(t) * r.max_abs_d);
  for (int k = 0; k < 3; ++k) {
    const Float4 pos = r.o[k] + t * r.d[k];
    p.lo[k] = pos - err;
    p.hi[k] = pos + err;
  }
  p.t = t;
}

// Lanes in `from_mask` take their values from `from` (near-only lanes keep their exit as the
// near segment's end, far-only lanes start the far segment at their entry).
inline void take_lanes(PacketPoint& p, const PacketPoint& from, unsigned from_mask) {
  const Int4 m = lanes_of(from_mask);
  for (int k = 0; k < 3; ++k) {
    p.lo[k] = select4(m, from.lo[k], p.lo[k]);
    p.hi[k] = select4(m, from.hi[k], p.hi[k]);
  }
  p.t = select4(m, from.t, p.t);
}

// The live points are the entry and the exit chain, at most one per level: depth + 2.
constexpr int kPacketStackSize = 100 + 8;

// A single-ray query (ClosestHit, AnyHit) per lane. Query::test(tree, ray, id) returns true
// when the lane is answered at once; Query::finished(t_exit) after a leaf.
template <class Query>
struct PacketQuery {
  Query lane[4];
  unsigned done = 0;  // lanes whose answer is final

  void leaf(const Tree& tree, const RayPacket& p, const KdNode& node, unsigned mask, const Float4& t_exit) {
    const LeafList list = tree.leaf_list(node);
    for (uint32_t j = 0; j < list.count; ++j) {
      const int32_t id = int32_t(list.ids[j]);
      unsigned m = mask & ~done;
      if (!m) return;
      m &= may_hit4(p, tree.vertex(id, 0), tree.vertex(id, 1), tree.vertex(id, 2));
      for (; m; m &= m - 1) {
        const int i = __builtin_ctz(m);
        if (lane[i].test(tree, p.ray[i], id)) done |= 1u << i;
      }
    }
    for (unsigned m = mask & ~done; m; m &= m - 1) {
      const int i = __builtin_ctz(m);
      if (lane[i].finished(t_exit[i])) done |= 1u << i;
    }
  }
};

template <class Query>
inline void traverse_ta_b_packet(const Tree& tree, const RayPacket& p, PacketQuery<Query>& q) {
  if (tree.nodes.empty()) return;
  float t0[4] = {0, 0, 0, 0}, t1[4] = {0, 0, 0, 0};
  unsigned live = 0;
  for (int i = 0; i < 4; ++i)
    if (clip_to_box(p.ray[i], tree.bounds4, t0[i], t1[i])) live |= 1u << i;
  q.done = 15u & ~live;
  if (!live) return;
  PacketPoint stack[kPacketStackSize];
  set_point4(stack[0], p, Float4{t0[0], t0[1], t0[2], t0[3]});
  set_point4(stack[1], p, Float4{t1[0], t1[1], t1[2], t1[3]});
  stack[0].node = stack[1].node = kNoNode;
  stack[0].prev = stack[1].prev = -1;
  stack[0].mask = stack[1].mask = 0;

  const KdNode* nodes = tree.nodes.data();
  int en = 0, ex = 1;
  unsigned mask = live;
  const KdNode* node = nodes;
  for (;;) {
    while (!node->is_leaf()) {
      const int k = node->axis();
      const Float4 s = splat(node->split);
      const PacketPoint& E = stack[en];
      const PacketPoint& X = stack[ex];
      // The single-ray tests, lane by lane: both ends left of the plane, or both right.
      const unsigned left_only = lane_mask((X.hi[k] < s) & (E.hi[k] < s)) & mask;
      const unsigned right_only = lane_mask(~(X.hi[k] < s) & (X.lo[k] > s) & (E.lo[k] > s)) & mask;
      const unsigned need_left = mask & ~right_only, need_right = mask & ~left_only;
      if (!need_right) {
        node = node + 1;
        continue;
      }
      if (!need_left) {
        node = nodes + node->above_child();
        continue;
      }
      const bool left_first = p.left_first[k];
      const uint32_t left = uint32_t(node - nodes) + 1, right = node->above_child();
      const unsigned near_mask = left_first ? need_left : need_right;
      const unsigned far_mask = left_first ? need_right : need_left;
      Float4 t = (s - p.o[k]) * p.inv_d[k];
      t = select4(t >= E.t, t, E.t);
      t = select4(t <= X.t, t, X.t);
      const int prev_exit = ex;
      ++ex;
      if (ex == en) ++ex;
      PacketPoint& c = stack[ex];
      set_point4(c, p, t);
      c.lo[k] = c.hi[k] = s;  // exact: the crossing lies in the plane
      if (const unsigned near_only = near_mask & ~far_mask) take_lanes(c, X, near_only);
      if (const unsigned far_only = far_mask & ~near_mask) take_lanes(c, E, far_only);
      c.node = left_first ? right : left;
      c.mask = far_mask;
      c.prev = prev_exit;
      mask = near_mask;
      node = nodes + (left_first ? left : right);
    }
    q.leaf(tree, p, *node, mask, stack[ex].t);
    // On to the next far subtree that still has a live lane.
    do {
      if (q.done == 15u) return;
      en = ex;
      if (stack[en].node == kNoNode) return;
      node = nodes + stack[en].node;
      mask = stack[en].mask & ~q.done;
      ex = stack[en].prev;
    } while (!mask);
  }
}

}  // namespace sl
