// SPDX-License-Identifier: GPL-3.0-or-later
#include "clip.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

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
    if (da <= 0) out[m++] = a;
    if ((da < 0 && db > 0) || (da > 0 && db < 0)) {
      // Written in place, coordinate by coordinate: a point built on the stack and copied
      // as a whole would be read back before its stores could be forwarded.
      const double s = da / (da - db);
      P3& p = out[m++];
      p.c[0] = kAxis == 0 ? plane : a.c[0] + s * (b.c[0] - a.c[0]);
      p.c[1] = kAxis == 1 ? plane : a.c[1] + s * (b.c[1] - a.c[1]);
      p.c[2] = kAxis == 2 ? plane : a.c[2] + s * (b.c[2] - a.c[2]);
    }
  }
  return m;
}

// clip_polygon against plane q of `voxel`, in the order lo x, hi x, lo y, hi y, lo z, hi z.
int clip_polygon_to(const P3* in, int n, P3* out, const Box& voxel, int q) {
  switch (q) {
    case 0: return clip_polygon<0, false>(in, n, out, voxel.lo[0]);
    case 1: return clip_polygon<0, true>(in, n, out, voxel.hi[0]);
    case 2: return clip_polygon<1, false>(in, n, out, voxel.lo[1]);
    case 3: return clip_polygon<1, true>(in, n, out, voxel.hi[1]);
    case 4: return clip_polygon<2, false>(in, n, out, voxel.lo[2]);
    default: return clip_polygon<2, true>(in, n, out, voxel.hi[2]);
  }
}

// The next float below / above a finite f, by its bits (std::nextafter is a libm call, and
// these run for every clipped triangle).
inline float step_down(float f) {
  if (f == 0.0f) return -std::numeric_limits<float>::denorm_min();
  uint32_t b;
  std::memcpy(&b, &f, 4);
  b = f > 0.0f ? b - 1 : b + 1;
  std::memcpy(&f, &b, 4);
  return f;
}
inline float step_up(float f) { return -step_down(-f); }

// float(x) rounded towards -inf / +inf (x finite).
inline float round_down(double x) {
  float f = float(x);
  return double(f) > x ? step_down(f) : f;
}
inline float round_up(double x) {
  float f = float(x);
  return double(f) < x ? step_up(f) : f;
}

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
  P3 buf_a[12], buf_b[12];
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
  // that keeps every vertex leaves the polygon as it is.
  void planes(const Box& voxel, int first, int last) {
    for (int q = first; q < last && n > 0; ++q) {
      const int k = q >> 1;
      if ((q & 1) ? reach_hi[k] < voxel.hi[k] : reach_lo[k] > voxel.lo[k]) continue;
      const int m = clip_polygon_to(in, n, out, voxel, q);
      if (m < 0) continue;
      n = m;
      std::swap(in, out);
    }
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
