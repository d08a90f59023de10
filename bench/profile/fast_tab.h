// SPDX-License-Identifier: GPL-3.0-or-later
// A prototype of the changes the benchmark recommends for native/src, kept here to measure
// them on the same tree (it is not used by the library):
//  1. TA_B points as 32-byte records addressed by pointer, and a next-axis table instead of
//     (k + 1) % 3;
//  2. leaf triangles copied in leaf order as 9 floats (no index indirection), tested by an
//     inlined watertight test with a branch-light sign check.
// Same decisions and the same float operations as traverse.h / triangle.h, so the answers
// are identical (the probe checks that).
#pragma once
#include <vector>

#include "kdtree.h"
#include "traverse.h"

namespace proto {
using namespace sl;

struct Packed {
  std::vector<float> tri;       // 9 floats per leaf reference, in leaf order
  std::vector<float> normal;    // 3 floats per leaf reference: (p1 - p0) x (p2 - p0), for plane t
  std::vector<int32_t> ids;     // triangle id per reference
  std::vector<uint32_t> first;  // per node: its first reference (leaves only)
};

inline Packed pack(const Tree& tree) {
  Packed p;
  p.first.assign(tree.nodes.size(), 0);
  for (size_t i = 0; i < tree.nodes.size(); ++i) {
    const KdNode& n = tree.nodes[i];
    if (!n.is_leaf()) continue;
    p.first[i] = uint32_t(p.ids.size());
    LeafList l = tree.leaf_list(n);
    for (uint32_t k = 0; k < l.count; ++k) {
      int32_t id = int32_t(l.ids[k]);
      p.ids.push_back(id);
      for (int c = 0; c < 3; ++c)
        for (int a = 0; a < 3; ++a) p.tri.push_back(tree.vertex(id, c)[a]);
      const float* v0 = tree.vertex(id, 0);
      const float* v1 = tree.vertex(id, 1);
      const float* v2 = tree.vertex(id, 2);
      float e1[3] = {v1[0] - v0[0], v1[1] - v0[1], v1[2] - v0[2]};
      float e2[3] = {v2[0] - v0[0], v2[1] - v0[1], v2[2] - v0[2]};
      p.normal.push_back(e1[1] * e2[2] - e1[2] * e2[1]);
      p.normal.push_back(e1[2] * e2[0] - e1[0] * e2[2]);
      p.normal.push_back(e1[0] * e2[1] - e1[1] * e2[0]);
    }
  }
  return p;
}

// plane_n: when not null, t is the distance to the triangle's plane, n.(p0 - o) / n.d, instead
// of the barycentric interpolation of the sheared z; the inside test is unchanged.
__attribute__((always_inline)) inline bool hit_tri(const Ray& r, const float* p, float tmin, float tmax, float& t_out,
                                                   const float* plane_n = nullptr) {
  const int kx = r.kx, ky = r.ky, kz = r.kz;
  const float ax0 = p[kx] - r.o[kx], ay0 = p[ky] - r.o[ky], az0 = p[kz] - r.o[kz];
  const float ax1 = p[3 + kx] - r.o[kx], ay1 = p[3 + ky] - r.o[ky], az1 = p[3 + kz] - r.o[kz];
  const float ax2 = p[6 + kx] - r.o[kx], ay2 = p[6 + ky] - r.o[ky], az2 = p[6 + kz] - r.o[kz];
  const float Ax = ax0 - r.sx * az0, Ay = ay0 - r.sy * az0;
  const float Bx = ax1 - r.sx * az1, By = ay1 - r.sy * az1;
  const float Cx = ax2 - r.sx * az2, Cy = ay2 - r.sy * az2;
  float U = Cx * By - Cy * Bx;
  float V = Ax * Cy - Ay * Cx;
  float W = Bx * Ay - By * Ax;
  float lo = std::fmin(U, std::fmin(V, W)), hi = std::fmax(U, std::fmax(V, W));
  if (lo < 0.0f && hi > 0.0f) return false;  // the common early-out, without the zero case
  if (U == 0.0f || V == 0.0f || W == 0.0f) {
    U = float(double(Cx) * double(By) - double(Cy) * double(Bx));
    V = float(double(Ax) * double(Cy) - double(Ay) * double(Cx));
    W = float(double(Bx) * double(Ay) - double(By) * double(Ax));
    if ((U < 0.0f || V < 0.0f || W < 0.0f) && (U > 0.0f || V > 0.0f || W > 0.0f)) return false;
  }
  const float det = U + V + W;
  if (det == 0.0f || !std::isfinite(det)) return false;
  float t;
  if (plane_n) {
    const float nd = plane_n[0] * r.d[0] + plane_n[1] * r.d[1] + plane_n[2] * r.d[2];
    t = (plane_n[0] * (p[0] - r.o[0]) + plane_n[1] * (p[1] - r.o[1]) + plane_n[2] * (p[2] - r.o[2])) / nd;
  } else {
    const float T = U * (r.sz * az0) + V * (r.sz * az1) + W * (r.sz * az2);
    t = T / det;
  }
  if (!(t >= tmin && t <= tmax)) return false;
  t_out = t;
  return true;
}

struct Point {
  float pos[3];
  float t;
  uint32_t node;
  int32_t prev;
  uint32_t pad[2];
};
static_assert(sizeof(Point) == 32, "32-byte points");

static const int kNext[3] = {1, 2, 0};
static const int kNext2[3] = {2, 0, 1};

struct Closest {
  float t = kInf;
  int32_t prim = -1;
  float limit;
  bool plane_t = false;
  explicit Closest(float tmax, bool plane = false) : limit(tmax), plane_t(plane) {}
  __attribute__((always_inline)) bool leaf(const Packed& pk, const Ray& r, uint32_t index, const KdNode& node, float t_exit) {
    const uint32_t n = node.prim_count(), f = pk.first[index];
    for (uint32_t i = 0; i < n; ++i) {
      float th;
      if (hit_tri(r, &pk.tri[9 * size_t(f + i)], r.tmin, limit, th, plane_t ? &pk.normal[3 * size_t(f + i)] : nullptr)) {
        const int32_t id = pk.ids[f + i];
        if (th < t || (th == t && id < prim)) { t = th; prim = id; limit = th; }
      }
    }
    return prim >= 0 && t <= t_exit;
  }
  bool done() const { return false; }
};

struct Any {
  bool hit = false;
  __attribute__((always_inline)) bool leaf(const Packed& pk, const Ray& r, uint32_t index, const KdNode& node, float) {
    const uint32_t n = node.prim_count(), f = pk.first[index];
    for (uint32_t i = 0; i < n; ++i) {
      float th;
      if (hit_tri(r, &pk.tri[9 * size_t(f + i)], r.tmin, r.tmax, th)) { hit = true; return true; }
    }
    return false;
  }
  bool done() const { return hit; }
};

template <class Query>
bool walk(const Tree& tree, const Packed& pk, const Ray& r, Query& q, uint32_t start, const Point& entry,
          const Point& exit) {
  Point stack[kStackSize];
  stack[0] = entry;
  stack[1] = exit;
  stack[1].node = kNoNode;
  stack[1].prev = -1;
  Point* en = stack;
  Point* ex = stack + 1;
  const KdNode* nodes = tree.nodes.data();
  uint32_t current = start;
  while (current != kNoNode) {
    const KdNode* node = nodes + current;
    while (!node->is_leaf()) {
      const int k = node->axis();
      const float s = node->split;
      const float e = en->pos[k], x = ex->pos[k];
      uint32_t far_child;
      if (e <= s) {
        if (x < s) { node = node->below(nodes); continue; }
        if (e == s) {
          if (x > s) { node = node->above(nodes); continue; }
          walk(tree, pk, r, q, uint32_t(node->above(nodes) - nodes), *en, *ex);
          if (q.done()) return true;
          node = node->below(nodes);
          continue;
        }
        far_child = uint32_t(node->above(nodes) - nodes);
        node = node->below(nodes);
      } else {
        if (s < x) { node = node->above(nodes); continue; }
        far_child = uint32_t(node->below(nodes) - nodes);
        node = node->above(nodes);
      }
      const float t = (s - r.o[k]) * r.inv_d[k];
      Point* p = ex + 1;
      if (p == en) ++p;
      p->prev = int32_t(ex - stack);
      p->t = t;
      p->node = far_child;
      const int k1 = kNext[k], k2 = kNext2[k];
      p->pos[k] = s;
      p->pos[k1] = r.o[k1] + t * r.d[k1];
      p->pos[k2] = r.o[k2] + t * r.d[k2];
      ex = p;
    }
    if (q.leaf(pk, r, uint32_t(node - nodes), *node, ex->t)) return true;
    en = ex;
    current = ex->node;
    ex = stack + en->prev;
  }
  return false;
}

template <class Query>
void traverse(const Tree& tree, const Packed& pk, const Ray& r, Query& q) {
  float a, b;
  if (tree.nodes.empty() || !clip_to_box(r, tree.bounds4, a, b)) return;
  Point entry, exit;
  entry.t = a;
  exit.t = b;
  for (int k = 0; k < 3; ++k) {
    entry.pos[k] = (a == 0.0f) ? r.o[k] : r.o[k] + a * r.d[k];
    exit.pos[k] = r.o[k] + b * r.d[k];
  }
  entry.node = exit.node = kNoNode;
  entry.prev = exit.prev = -1;
  walk(tree, pk, r, q, Tree::kRoot, entry, exit);
}

}  // namespace proto
