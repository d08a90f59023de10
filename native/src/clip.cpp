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
  b.clip_to(voxel);
  return b;
}

void overlap_bounds_split(const float* p0, const float* p1, const float* p2, const Box& left_voxel,
                          const Box& right_voxel, Box& left, Box& right) {
  left = overlap_bounds(p0, p1, p2, left_voxel);
  right = overlap_bounds(p0, p1, p2, right_voxel);
}

namespace {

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

// The bounds of some points in double, as they are gathered. Each bound in a variable of its
// own: as arrays indexed by axis, GCC kept them in memory, and every point waited on the
// stores of the one before.
struct Gathered {
  double lo0 = INFINITY, lo1 = INFINITY, lo2 = INFINITY;
  double hi0 = -INFINITY, hi1 = -INFINITY, hi2 = -INFINITY;
  void add(double x, double y, double z) {
    lo0 = x < lo0 ? x : lo0;
    lo1 = y < lo1 ? y : lo1;
    lo2 = z < lo2 ? z : lo2;
    hi0 = x > hi0 ? x : hi0;
    hi1 = y > hi1 ? y : hi1;
    hi2 = z > hi2 ? z : hi2;
  }
  // Rounded outward by `slack` and a relative margin, and kept within `within`; `within`
  // itself where nothing was gathered or rounding leaves nothing inside it.
  Box finish(double slack, const Box& within) const {
    if (!(lo0 <= hi0)) return within;
    const double lo[3] = {lo0, lo1, lo2}, hi[3] = {hi0, hi1, hi2};
    Box b;
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = max_f(round_down(lo[k] - (std::fabs(lo[k]) * 1e-12 + slack)), within.lo[k]);
      b.hi[k] = min_f(round_up(hi[k] + (std::fabs(hi[k]) * 1e-12 + slack)), within.hi[k]);
      if (!(b.lo[k] <= b.hi[k])) return within;
    }
    return b;
  }
};

// A triangle cut by the plane x[kAxis] = plane: the bounds of its part at or below the plane
// (below) and at or above it (above), in one pass. A corner goes to each side it lies on; the
// corner of an edge crossing the plane, a + s (b - a) with s = da / (da - db) from the edge's
// first corner a (Sutherland-Hodgman's), goes to both. Which side a corner lies on is exact:
// the difference of two floats, rounded to double, has the exact difference's sign.
//
// A clipped corner is off by about 2^-53 (|a| + |b|) in every coordinate, and a triangle with a
// far corner (1e38 next to features of 1e-5, found by the fuzzer) makes that far larger than
// the corner itself; so the bounds are widened by 1e-14 of the triangle's largest |coordinate|
// (a wide margin over the 4 2^-53 of one clip), besides 1e-12 of their own size.
template <int kAxis, bool kBelow, bool kAbove>
void cut_triangle(const float* p0, const float* p1, const float* p2, double plane, double& slack, Gathered& below,
                  Gathered& above) {
  const float* src[3] = {p0, p1, p2};
  double c[3][3], d[3];
  double magnitude = 0.0;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      c[i][k] = src[i][k];
      const double m = std::fabs(c[i][k]);  // finite: a plain max, not fmax's call
      magnitude = m > magnitude ? m : magnitude;
    }
    d[i] = c[i][kAxis] - plane;
    if (kBelow && d[i] <= 0) below.add(c[i][0], c[i][1], c[i][2]);
    if (kAbove && d[i] >= 0) above.add(c[i][0], c[i][1], c[i][2]);
  }
  slack = 1e-14 * magnitude;
  for (int i = 0; i < 3; ++i) {
    const int j = i + 1 < 3 ? i + 1 : 0;
    const double da = d[i], db = d[j];
    if (!((da < 0 && db > 0) || (da > 0 && db < 0))) continue;
    const double s = da / (da - db);
    const double* a = c[i];
    const double* b = c[j];
    const double x = kAxis == 0 ? plane : a[0] + s * (b[0] - a[0]);
    const double y = kAxis == 1 ? plane : a[1] + s * (b[1] - a[1]);
    const double z = kAxis == 2 ? plane : a[2] + s * (b[2] - a[2]);
    if (kBelow) below.add(x, y, z);
    if (kAbove) above.add(x, y, z);
  }
}

// cut_triangle with the axis a run-time value: the node's split axis, the same for all its
// straddlers, so the switch's jump is predicted.
template <bool kBelow, bool kAbove>
void cut(int axis, const float* p0, const float* p1, const float* p2, double plane, double& slack, Gathered& below,
         Gathered& above) {
  switch (axis) {
    case 0: cut_triangle<0, kBelow, kAbove>(p0, p1, p2, plane, slack, below, above); break;
    case 1: cut_triangle<1, kBelow, kAbove>(p0, p1, p2, plane, slack, below, above); break;
    default: cut_triangle<2, kBelow, kAbove>(p0, p1, p2, plane, slack, below, above); break;
  }
}

}  // namespace

void clip_triangle_bounds_split(const float* p0, const float* p1, const float* p2, int axis, float split,
                                const Box& left_within, const Box& right_within, Box& left, Box& right) {
  Gathered below, above;
  double slack = 0.0;
  cut<true, true>(axis, p0, p1, p2, split, slack, below, above);
  left = below.finish(slack, left_within);
  right = above.finish(slack, right_within);
}

Box clip_triangle_bounds_side(const float* p0, const float* p1, const float* p2, int axis, float split, bool right,
                              const Box& within) {
  Gathered below, above;
  double slack = 0.0;
  if (right) {
    cut<false, true>(axis, p0, p1, p2, split, slack, below, above);
    return above.finish(slack, within);
  }
  cut<true, false>(axis, p0, p1, p2, split, slack, below, above);
  return below.finish(slack, within);
}

}  // namespace sl
