// SPDX-License-Identifier: GPL-3.0-or-later
// A single ray's first look at a leaf's triangles, four at a time: the watertight test's
// first rejection (edge functions of differing signs, triangle.h) in SSE registers, so that
// only the triangles it cannot reject go on, one by one, to the rest of the test
// (hit_after_edges), with the edge values computed here.
//
// The lanes repeat intersect_triangle's float operations in its order (the library is built
// with -ffp-contract=off, so neither side is fused), so a lane's edge functions are bit for bit
// the scalar ones and a triangle is rejected here exactly where intersect_triangle would reject
// it at that step: no answer changes, only the work.
#pragma once
#include <cstdint>

#include "common.h"
#include "kdtree.h"
#include "triangle.h"

namespace sl {

#if defined(__SSE__)
// Bit i set where triangle ids[i] (i < 4) surely misses the ray; where some does not, `out`
// gets the edge values the rest of its test starts from (lane i for triangle ids[i]). Always
// inlined: as a call, `out` went through memory, and on tree-115k's random rays that cost
// about what reusing the values saved (callgrind: +0.4 % instructions, against -0.4 % inlined).
template <bool kExact>
__attribute__((always_inline)) inline unsigned edge_misses4(const Tree& tree, const Ray& r, const uint32_t* ids,
                                                         LaneEdges<Float4>& out) {
  // Corner c of the four triangles as x, y, z rows: each corner read as four floats (its x, y,
  // z and the next vertex's x: Tree::vertices has one float of padding), then transposed.
  Float4 x[3], y[3], z[3];
#pragma GCC unroll 3
  for (int c = 0; c < 3; ++c) {
    __m128 p0 = _mm_loadu_ps(tree.vertex(int32_t(ids[0]), c));
    __m128 p1 = _mm_loadu_ps(tree.vertex(int32_t(ids[1]), c));
    __m128 p2 = _mm_loadu_ps(tree.vertex(int32_t(ids[2]), c));
    __m128 p3 = _mm_loadu_ps(tree.vertex(int32_t(ids[3]), c));
    _MM_TRANSPOSE4_PS(p0, p1, p2, p3);
    x[c] = Float4(p0);
    y[c] = Float4(p1);
    z[c] = Float4(p2);
  }
  const Float4* axis[3] = {x, y, z};
  const Float4 *px = axis[r.kx], *py = axis[r.ky], *pz = axis[r.kz];
  const Float4 ox = splat(r.o[r.kx]), oy = splat(r.o[r.ky]), oz = splat(r.o[r.kz]);
  const Float4 sx = splat(r.sx), sy = splat(r.sy);
  const Float4 ax[3] = {px[0] - ox, px[1] - ox, px[2] - ox};
  const Float4 ay[3] = {py[0] - oy, py[1] - oy, py[2] - oy};
  const Float4 az[3] = {pz[0] - oz, pz[1] - oz, pz[2] - oz};
  const EdgeFunctions<Float4> e(ax, ay, az, sx, sy);
  Int4 unsure;  // exact edges: the survivors hit_after_edges must settle
  const unsigned misses = lane_mask(e.template misses<kExact>(ax, ay, az, sx, sy, unsure));
  if (misses != 15u) set_lane_edges(out, e, ax, ay, az, unsure);
  return misses;
}
#endif

// Calls test(id, edges) for each triangle of the leaf that the four-wide first look leaves, in
// leaf order, until it returns true; true when one did. `edges` points to the triangle's edge
// values from that look, so its test goes on from them (recomputed, they cost about 30
// instructions a triangle), or is null for the last one to three triangles, which go to
// test() directly: a last group of three filled by repeating one (tried) cost the random ray
// sets 4 to 7 % more instructions than testing them one by one.
// Always inlined: as a call, the random ray sets ran 4 to 7 % more instructions.
template <bool kExact, class Test>
__attribute__((always_inline)) inline bool for_each_candidate(const Tree& tree, const Ray& r, const LeafList& list, Test test) {
  uint32_t i = 0;
#if defined(__SSE__)
  for (; i + 4 <= list.count; i += 4) {
    LaneEdges<Float4> edges;
    unsigned left = ~edge_misses4<kExact>(tree, r, list.ids + i, edges) & 15u;
    while (left) {
      const int j = __builtin_ctz(left);
      left &= left - 1;
      const EdgeValues e = edges.lane(j);
      if (test(int32_t(list.ids[i + j]), &e)) return true;
    }
  }
#endif
  for (; i < list.count; ++i)
    if (test(int32_t(list.ids[i]), nullptr)) return true;
  return false;
}

}  // namespace sl
