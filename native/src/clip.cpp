// SPDX-License-Identifier: GPL-3.0-or-later
#include "clip.h"

#include <cmath>
#include <cstdint>
#include <cstring>

namespace sl {

Box overlap_bounds(const float* p0, const float* p1, const float* p2, const Box& voxel) {
  Box b;
  b.extend(p0);
  b.extend(p1);
  b.extend(p2);
  for (int k = 0; k < 3; ++k) {
    b.lo[k] = max_f(b.lo[k], voxel.lo[k]);
    b.hi[k] = min_f(b.hi[k], voxel.hi[k]);
  }
  return b;
}

namespace {

struct P3 {
  double c[3];
};

// Sutherland-Hodgman against one axis-aligned plane; keeps the side where
// sign * (x[kAxis] - plane) <= 0, sign -1 for a voxel's lower plane, +1 for its upper one. A
// triangle clipped by 6 planes has at most 9 vertices. Returns -1, writing nothing, when every
// vertex is kept: the output would equal the input. One copy per plane of a voxel: with the
// axis a variable, each new corner's three coordinates took a loop with a branch on the axis.
template <int kAxis, bool kUpper>
int clip_polygon(const P3* in, int n, P3* out, double plane) {
  constexpr double sign = kUpper ? 1.0 : -1.0;
  double d[12];
  bool all_in = true;
  for (int i = 0; i < n; ++i) {
    d[i] = sign * (in[i].c[kAxis] - plane);
    all_in &= d[i] <= 0;
  }
  if (all_in) return -1;
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const int j = i + 1 < n ? i + 1 : 0;
    const P3& a = in[i];
    const P3& b = in[j];
    const double da = d[i], db = d[j];
    // Without a branch (which side a corner lies on is the data's): both candidates are
    // written, each into the next free slot, and kept by moving on past it. The buffers have
    // room for the slot past the last corner that this may write (Clipper's buffers).
    out[m] = a;
    m += da <= 0;
    const bool crosses = ((da < 0) & (db > 0)) | ((da > 0) & (db < 0));
    // Written in place, coordinate by coordinate: a point built on the stack and copied as a
    // whole would be read back before its stores could be forwarded. Where the edge does not
    // cross, s may be infinite or NaN: that point is not kept.
    const double s = da / (da - db);
    P3& p = out[m];
    p.c[0] = kAxis == 0 ? plane : a.c[0] + s * (b.c[0] - a.c[0]);
    p.c[1] = kAxis == 1 ? plane : a.c[1] + s * (b.c[1] - a.c[1]);
    p.c[2] = kAxis == 2 ? plane : a.c[2] + s * (b.c[2] - a.c[2]);
    m += crosses;
  }
  return m;
}

// float(x) rounded towards -inf (x finite): float(x), or the next float below it where that
// lies above x, by the bits (std::nextafter is a libm call, and these run for every clipped
// triangle). Without a branch: whether float(x) rounded up or down is a coin toss, and as
// branches these were a tenth of the build's mispredicted ones (callgrind --branch-sim).
inline float round_down(double x) {
  const float f = float(x);
  uint32_t b;
  std::memcpy(&b, &f, 4);
  // The float below f: one step of the magnitude up for a negative f, down for a positive
  // one, and -denorm_min below either zero.
  const uint32_t below = (b & 0x7fffffffu) == 0 ? 0x80000001u : (b & 0x80000000u) ? b + 1 : b - 1;
  const uint32_t out = double(f) > x ? below : b;
  float r;
  std::memcpy(&r, &out, 4);
  return r;
}
// float(x) rounded towards +inf (x finite): the mirror image, since rounding to nearest is.
inline float round_up(double x) { return -round_down(-x); }

}  // namespace

namespace {

// A triangle prepared for clipping: its corners in double, its bounds, and its magnitude.
struct Prepared {
  P3 corner[3];
  Box bounds;
  double magnitude = 0.0;  // the largest |coordinate|
  Prepared(const float* p0, const float* p1, const float* p2) {
    const float* src[3] = {p0, p1, p2};
    for (int i = 0; i < 3; ++i) {
      bounds.extend(src[i]);
      for (int k = 0; k < 3; ++k) {
        corner[i].c[k] = src[i][k];
        const double m = std::fabs(double(src[i][k]));  // finite: a plain max, not fmax's call
        magnitude = m > magnitude ? m : magnitude;
      }
    }
  }
  Box overlap(const Box& voxel) const {
    Box b = bounds;
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = max_f(b.lo[k], voxel.lo[k]);
      b.hi[k] = min_f(b.hi[k], voxel.hi[k]);
    }
    return b;
  }
};

// A clipped corner a + s (b - a) is off by about 2^-53 (|a| + |b|) in every coordinate, and a
// triangle with a far corner (1e38 next to features of 1e-5, found by the fuzzer) makes that
// far larger than the corner itself. So every corner of a polygon clipped from the triangle
// lies within this of the triangle's bounds (six clips at most: < 16 * 2^-53 M for the
// triangle's magnitude M, so 1e-14 M leaves a margin), and its bounds are widened by it too.
inline double clip_slack(const Prepared& tri) { return 1e-14 * tri.magnitude; }

// A polygon being clipped plane by plane, between two buffers.
struct Clipper {
  // Nine corners at most (above), and room to spare: clip_polygon may write one slot past its
  // last corner.
  P3 buf_a[13], buf_b[13];
  P3* in = buf_a;
  P3* out = buf_b;
  int n = 0;
  // The triangle's bounds widened by the clipped corners' rounding (Clipper::bounds): a plane
  // outside them keeps every vertex of every polygon clipped from the triangle, so it is not
  // tried (clip_polygon would return -1).
  double reach_lo[3], reach_hi[3];

  void start(const Prepared& tri, const P3* poly, int count) {
    n = count;
    for (int i = 0; i < count; ++i) in[i] = poly[i];
    const double slack = clip_slack(tri);
    for (int k = 0; k < 3; ++k) {
      reach_lo[k] = double(tri.bounds.lo[k]) - slack;
      reach_hi[k] = double(tri.bounds.hi[k]) + slack;
    }
  }
  // Planes [first, last) of the voxel, in the order lo x, hi x, lo y, hi y, lo z, hi z. A plane
  // that keeps every vertex leaves the polygon as it is. Each plane is its own call, not one
  // call switched on the plane, whose jump was all of the build's mispredicted indirect
  // branches (callgrind --branch-sim: 0.53M on tree-115k; the time did not change measurably).
  void planes(const Box& voxel, int first, int last) {
    plane<0, false>(voxel.lo[0], first, last);
    plane<0, true>(voxel.hi[0], first, last);
    plane<1, false>(voxel.lo[1], first, last);
    plane<1, true>(voxel.hi[1], first, last);
    plane<2, false>(voxel.lo[2], first, last);
    plane<2, true>(voxel.hi[2], first, last);
  }
  template <int kAxis, bool kUpper>
  void plane(double at, int first, int last) {
    constexpr int q = 2 * kAxis + int(kUpper);
    if (q < first || q >= last || n == 0) return;
    if (kUpper ? reach_hi[kAxis] < at : reach_lo[kAxis] > at) return;
    const int m = clip_polygon<kAxis, kUpper>(in, n, out, at);
    if (m < 0) return;
    n = m;
    std::swap(in, out);
  }
  // Bounds of the clipped polygon, rounded outward and kept within the fallback.
  Box bounds(const Prepared& tri, const Box& fallback) const {
    if (n == 0) return fallback;
    // Each bound in a variable of its own: as arrays indexed by axis, GCC kept them in memory,
    // and every vertex waited on the stores of the one before.
    double lo0 = in[0].c[0], lo1 = in[0].c[1], lo2 = in[0].c[2];
    double hi0 = lo0, hi1 = lo1, hi2 = lo2;
    for (int i = 1; i < n; ++i) {
      const double x = in[i].c[0], y = in[i].c[1], z = in[i].c[2];
      lo0 = x < lo0 ? x : lo0;
      lo1 = y < lo1 ? y : lo1;
      lo2 = z < lo2 ? z : lo2;
      hi0 = x > hi0 ? x : hi0;
      hi1 = y > hi1 ? y : hi1;
      hi2 = z > hi2 ? z : hi2;
    }
    double lo[3] = {lo0, lo1, lo2}, hi[3] = {hi0, hi1, hi2};
    const double slack = clip_slack(tri);
    Box b;
    for (int k = 0; k < 3; ++k) {
      lo[k] -= std::fabs(lo[k]) * 1e-12 + slack;
      hi[k] += std::fabs(hi[k]) * 1e-12 + slack;
      b.lo[k] = max_f(round_down(lo[k]), fallback.lo[k]);
      b.hi[k] = min_f(round_up(hi[k]), fallback.hi[k]);
      if (!(b.lo[k] <= b.hi[k])) return fallback;
    }
    return b;
  }
};

}  // namespace

Box clip_triangle_bounds(const float* p0, const float* p1, const float* p2, const Box& voxel) {
  const Prepared tri(p0, p1, p2);
  Clipper c;
  c.start(tri, tri.corner, 3);
  c.planes(voxel, 0, 6);
  return c.bounds(tri, tri.overlap(voxel));
}

void clip_triangle_bounds_split(const float* p0, const float* p1, const float* p2, const Box& left_voxel,
                                const Box& right_voxel, int axis, Box& left, Box& right) {
  const Prepared tri(p0, p1, p2);
  // Both voxels have the same planes before the split axis's: clip against those once.
  Clipper l;
  l.start(tri, tri.corner, 3);
  l.planes(left_voxel, 0, 2 * axis);
  Clipper r;
  r.start(tri, l.in, l.n);
  l.planes(left_voxel, 2 * axis, 6);
  r.planes(right_voxel, 2 * axis, 6);
  left = l.bounds(tri, tri.overlap(left_voxel));
  right = r.bounds(tri, tri.overlap(right_voxel));
}

void overlap_bounds_split(const float* p0, const float* p1, const float* p2, const Box& left_voxel,
                          const Box& right_voxel, Box& left, Box& right) {
  const Prepared tri(p0, p1, p2);
  left = tri.overlap(left_voxel);
  right = tri.overlap(right_voxel);
}

}  // namespace sl
