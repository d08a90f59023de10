// SPDX-License-Identifier: GPL-3.0-or-later
// Watertight ray/triangle intersection (Woop, Benthin and Wald, JCGT 2013), double-sided.
//
// The ray is sheared so that it runs along +z; each triangle edge then becomes a 2D edge
// function evaluated on the same transformed vertex coordinates in every triangle that shares
// the edge, so a ray through a shared edge or vertex cannot pass between the triangles. Edge
// values that come out exactly zero are recomputed in double, as the paper prescribes.
#pragma once
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "common.h"
#include "compensated.h"
#include "expansion.h"

namespace sl {

// o, d and 1/d are read per axis (o[k]) and as registers (o4), lane 3 being 0 (1/d: +inf).
struct Ray {
  union { Float4 o4; float o[4]; };
  union { Float4 d4; float d[4]; };
  union { Float4 inv_d4; float inv_d[4]; };  // 1/d per axis, +-inf where d is +-0 (the sign of zero is kept)
  Float4 moving4;              // per axis 1 where d[k] != 0, else 0 (o[k] + t d[k] is then exact)
  float tmin, tmax;
  float max_abs_o, max_abs_d;  // scale of o (with an underflow floor: setup_ray) and of d, for TA_B's bounds
  double t_unscale;            // d is scaled by it, tmin, tmax divided; a found t is multiplied by it
  double tmin_user, tmax_user; // the caller's bounds, which a hit must meet exactly
  // Watertight shear: kz is the dominant axis of d; kx, ky follow it (swapped when d[kz] < 0
  // to keep the winding).
  int kx, ky, kz;
  float sx, sy, sz;
  // The tree's precise_t = 0 (SlBuildOptions): a hit's t from the triangle's plane in float
  // instead of in double (fast_t_hit). setup_ray leaves it false.
  bool fast_t;
  // The tree's exact_edges = 1: hit or miss exactly as for the caller's ray, an edge within
  // its rounding bound decided by its exact sign (EdgeFunctions::error_bounds). setup_ray
  // leaves it false.
  bool exact_edges;
};

// std::frexp's exponent of a finite x > 0 (x = f 2^e with f in [0.5, 1)), read from the bits
// for normal numbers: frexp and ldexp are library calls, and this runs once per ray.
inline int frexp_exponent(float x) {
  uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const int biased = int((bits >> 23) & 0xffu);
  if (biased == 0) {  // denormal
    int e = 0;
    std::frexp(x, &e);
    return e;
  }
  return biased - 126;
}

// 2^e as a float, for e in [-126, 127].
inline float pow2f(int e) {
  const uint32_t bits = uint32_t(127 + e) << 23;
  float x;
  std::memcpy(&x, &bits, sizeof x);
  return x;
}

// 2^e as a double, for e within the normal range.
inline double pow2(int e) {
  const uint64_t bits = uint64_t(1023 + e) << 52;
  double x;
  std::memcpy(&x, &bits, sizeof x);
  return x;
}

// The axis of the largest of |d|'s components ax, ay, az (ties go to the later axis): the
// shear's kz here, and the packets' and ray order's shared rule (packet.h, ray_order.cpp).
// ax > ay ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2), from the three comparisons at once: as
// branches, random rays mispredicted them about every other ray.
inline int dominant_axis(float ax, float ay, float az) {
  static constexpr int8_t kAxis[8] = {2, 2, 2, 0, 1, 2, 1, 0};  // [ax > ay | ax > az << 1 | ay > az << 2]
  return kAxis[int(ax > ay) | int(ax > az) << 1 | int(ay > az) << 2];
}

// False for a ray that can hit nothing: NaN or infinite origin, zero or NaN direction,
// NaN bounds or tmin > tmax.
//
// The direction is rescaled by a power of two so that its largest component lies in
// [2^63, 2^64), and tmin, tmax with it; the caller multiplies the t it finds by t_unscale.
// Power-of-two scaling is exact, so for ordinary rays every result is bit for bit what it
// would be unscaled, but t = distance / |d| then stays a normal float32 for any distance
// between about 2e-19 and 2 * FLT_MAX: a direction of 1e36 no longer pushes t into the
// denormals, where its rounding is far worse than the bounds TA_B relies on (a fuzzer
// finding: a ray from inside a closed box leaked with t = 4e-42), and an origin at -1e38 with
// a unit-sized direction no longer overflows t (a scale of [0.5, 1) did, found next).
inline bool setup_ray(Ray& r, const float* o, const float* d_in, float tmin, float tmax) {
  r.t_unscale = 1.0;
  const Float4 o4{o[0], o[1], o[2], 0.0f}, d_in4{d_in[0], d_in[1], d_in[2], 0.0f};
  // x - x is 0 exactly for finite x, NaN for an infinity or NaN.
  if (lane_mask((o4 - o4 == Float4{}) & (d_in4 - d_in4 == Float4{})) != 15u || !(tmin <= tmax)) return false;
  const Float4 abs_d_in = fabs_lanes(d_in4);
  const float m = max_f(abs_d_in[0], max_f(abs_d_in[1], abs_d_in[2]));
  if (m == 0.0f) return false;
  const int e = 64 - frexp_exponent(m);  // in [-64, 213]
  const double scale = pow2(e), unscale = pow2(-e);  // d is multiplied, every t divided, by scale
  // Multiplied by 2^e in float: one rounding of the exact product, as in double and then
  // rounded to float. Beyond float's 2^127 in two steps; scaling up, both are exact.
  const Float4 d4 = e <= 127 ? d_in4 * splat(pow2f(e)) : (d_in4 * splat(pow2f(127))) * splat(pow2f(e - 127));
  r.t_unscale = scale;
  r.o4 = o4;
  r.d4 = d4;
  r.inv_d4 = splat(1.0f) / d4;
  r.moving4 = Float4(Int4(d4 != Float4{}) & Int4(splat(1.0f)));
  const float* d = r.d;
  // The scaled bounds are rounded outward (they only prune); a hit is accepted against the
  // caller's own bounds, in double, so a tmin that underflows when scaled still holds.
  r.tmin_user = tmin;
  r.tmax_user = tmax;
  const double lo = double(tmin) * unscale, hi = double(tmax) * unscale;  // exact as a division
  r.tmin = float(lo);
  if (double(r.tmin) > lo) r.tmin = std::nextafter(r.tmin, -kInf);
  r.tmax = float(hi);
  if (double(r.tmax) < hi) r.tmax = std::nextafter(r.tmax, kInf);
  const Float4 abs_d = fabs_lanes(d4), abs_o = fabs_lanes(o4);
  r.max_abs_d = max_f(abs_d[0], max_f(abs_d[1], abs_d[2]));
  // A t that underflows (below float's normal range in the ray's scaled units) is off by up to
  // 2^-150 absolute, not relative, and o + t d by up to 2^-149 max|d|: TA_B's rounding bound
  // (kPointError (max_abs_o + |t| max|d|), traverse.h) gets that floor through max_abs_o, as
  // 2^-149 / kPointError = 2^-128 of max|d| (max|d| < 2^64: below 2^-64). Rounded into |o| it
  // vanishes for any origin with a coordinate beyond 2^-40 (1e-12). A fuzzer finding: an
  // origin 2.4e-38 from one split plane and 9e-38 from another, whose crossings both
  // underflowed to t = -0, skipped the cell between them and a triangle in it (tmin < 0).
  // 2^-128 is itself subnormal, and a subnormal operand costs this CPU a slow path of its own
  // (1.02x to 1.11x the speed of whole ray sets without it, lib_ab): so two steps of 2^-64,
  // each exact, as max|d| lies in [2^63, 2^64] (and the product in [2^-65, 2^-64]).
  r.max_abs_o = max_f(abs_o[0], max_f(abs_o[1], abs_o[2])) + (0x1p-64f * r.max_abs_d) * 0x1p-64f;
  const int kz = dominant_axis(abs_d[0], abs_d[1], abs_d[2]);
  // kx, ky: the next two axes after kz, swapped where d[kz] < 0 so the winding is kept; from a
  // table, not a branch (random rays' signs are coin tosses).
  static constexpr int8_t kX[6] = {1, 2, 0, 2, 0, 1}, kY[6] = {2, 0, 1, 1, 2, 0};  // [kz + 3 (d[kz] < 0)]
  const int turn = kz + 3 * int(d[kz] < 0.0f);
  const int kx = kX[turn], ky = kY[turn];
  r.kx = kx;
  r.ky = ky;
  r.kz = kz;
  r.sx = d[kx] / d[kz];
  r.sy = d[ky] / d[kz];
  r.sz = r.inv_d[kz];  // 1 / d[kz]
  r.fast_t = false;
  r.exact_edges = false;
  return true;
}

// plane_t's careful path: num = n . (base - o) and den = n . d, with n = (b - a) x (c - b),
// in twice double's precision throughout: n is kept as hi + lo, since a normal rounded to
// double is not enough where base - o is long and n's components cancel against each other
// in num (a fuzzer finding: a corner at 1e30, 5e17 from the others, got t = 0 for a true 1).
// Out of line and marked cold: it has not run once on the bench's ray sets, and inlined it
// made every plane_t call cost about 100 instructions more (spills around code that never
// runs).
__attribute__((noinline, cold)) inline void plane_terms_compensated(const Ray& r, const float* a, const float* b,
                                                                    const float* c, const float* base, double& num,
                                                                    double& den) {
  double n_hi[3], n_lo[3], to_base_hi[3], to_base_lo[3];
  cross_compensated(a, b, c, n_hi, n_lo);
  TwoDoubles to_base[3];
  exact_sub3(base, r.o, to_base);
  for (int k = 0; k < 3; ++k) {
    to_base_hi[k] = to_base[k].hi;
    to_base_lo[k] = to_base[k].lo;
  }
  const double d[3] = {r.d[0], r.d[1], r.d[2]}, zero[3] = {0.0, 0.0, 0.0};
  num = dot3_compensated(n_hi, n_lo, to_base_hi, to_base_lo);
  den = dot3_compensated(n_hi, n_lo, d, zero);
}

// n = u x v exactly, for u and v given exactly as hi + lo per axis.
inline void exact_cross(const TwoDoubles* u, const TwoDoubles* v, Expansion* n) {
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    n[k].add_product(u[i], v[j], 1.0);
    n[k].add_product(u[j], v[i], -1.0);
  }
}

// The careful path's last resort, exact: num and den as expansions (expansion.h) from the
// exact edges and base - o, each rounded once at the end. Taken where the compensated terms
// could still be off by 2^-26 of themselves: a fuzzer finding, a triangle with corners 1e30
// and 1e31 from a ray that runs nearly in its plane, got t = 0.99991 for a true 1.
__attribute__((noinline, cold)) inline void plane_terms_exact(const Ray& r, const float* a, const float* b,
                                                              const float* c, const float* base, double& num,
                                                              double& den) {
  TwoDoubles u[3], v[3], to_base[3];  // u = b - a, v = c - b, base - o: each exactly hi + lo
  exact_sub3(b, a, u);
  exact_sub3(c, b, v);
  exact_sub3(base, r.o, to_base);
  Expansion n[3];
  exact_cross(u, v, n);
  Expansion num_exact, den_exact;
  for (int k = 0; k < 3; ++k) {
    num_exact.add_scaled(n[k], to_base[k].hi);
    num_exact.add_scaled(n[k], to_base[k].lo);
    den_exact.add_scaled(n[k], double(r.d[k]));
  }
  num = num_exact.estimate();
  den = den_exact.estimate();
}

// plane_t's careful path: num and den in twice double's precision, and exactly where even
// that could leave 2^-26 of them in doubt. The test is plane_t's with twice the precision:
// the compensated terms are off by less than about 2^-98 of plane_t's bound (d_bound or
// tb_bound, squared) instead of 2^-50 (cross_compensated's 2^-106 of each product, Dot2's
// 2^-104). One call out of line for both, so plane_t's common path stays as it was.
__attribute__((noinline, cold)) inline void plane_terms_careful(const Ray& r, const float* a, const float* b,
                                                                const float* c, const float* base, double d_bound,
                                                                double tb_bound, double& num, double& den) {
  plane_terms_compensated(r, a, b, c, base, num, den);
  if (d_bound > 0x1p144 * (den * den) || tb_bound > 0x1p144 * (num * num)) plane_terms_exact(r, a, b, c, base, num, den);
}

// The part of plane_t that does not depend on the ray: the plane's normal from the triangle's
// two shorter edges (they meet at the corner opposite the longest), so a sliver with one far
// corner keeps its small side: with the normal taken from the far corner's edges the fuzzer
// found t = 0 for a true 0.998. Rays of a packet that pass one triangle's edge test share it.
// Written out per case rather than with indexed edge arrays: this runs for every ray that
// passes a triangle's inside test, and the indexed form cost twice the instructions.
struct TrianglePlane {
  double n[3];
  double ac2;                           // |a|^2 |c|^2 of the two edges
  const float *a_from, *c_from, *c_to;  // a runs a_from -> c_from, c runs c_from -> c_to
};

__attribute__((always_inline)) inline TrianglePlane triangle_plane(const float* p0, const float* p1, const float* p2) {
  struct D3 { double x, y, z; };
  auto sub = [](const float* b, const float* a) { return D3{double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]}; };
  auto len2 = [](const D3& e) { return e.x * e.x + e.y * e.y + e.z * e.z; };
  const D3 e0 = sub(p1, p0), e1 = sub(p2, p1), e2 = sub(p0, p2);  // e[i] = q[i+1] - q[i]
  const double l0 = len2(e0), l1 = len2(e1), l2 = len2(e2);
  // Longest edge i; the other two, i1 = i + 1 and i2 = i + 2, meet at corner q[i2]:
  // a = e[i1] (q[i1] -> q[i2]), c = e[i2] (q[i2] -> q[i]).
  D3 a, c;
  double la, lc;  // |a|^2, |c|^2
  TrianglePlane pl;
  if (l0 >= l1 ? l0 >= l2 : false) {          // longest e0
    a = e1, c = e2, la = l1, lc = l2, pl.a_from = p1, pl.c_from = p2, pl.c_to = p0;
  } else if (l0 >= l1 || l1 < l2) {           // longest e2
    a = e0, c = e1, la = l0, lc = l1, pl.a_from = p0, pl.c_from = p1, pl.c_to = p2;
  } else {                                    // longest e1
    a = e2, c = e0, la = l2, lc = l0, pl.a_from = p2, pl.c_from = p0, pl.c_to = p1;
  }
  pl.n[0] = a.y * c.z - a.z * c.y;
  pl.n[1] = a.z * c.x - a.x * c.z;
  pl.n[2] = a.x * c.y - a.y * c.x;
  pl.ac2 = la * lc;
  return pl;
}

// The plane's num = n . tb and den = n . d (tb = base - o), and the bounds that say whether
// double's rounding could cost them more than 2^-26 of themselves (needs_care(): then
// plane_terms_careful decides). One expression for a single ray (Dv = double, plane_t) and for
// two lanes of a packet (Dv = Double2, packet.h), so both round alike, bit for bit.
template <class Dv>
struct PlaneTerms {
  Dv num, den, d_bound, tb_bound;
  SL_LANES_INLINE PlaneTerms(const TrianglePlane& pl, const Dv* tb, const Dv* d, const Dv& max_d) {
    den = pl.n[0] * d[0] + pl.n[1] * d[1] + pl.n[2] * d[2];
    num = pl.n[0] * tb[0] + pl.n[1] * tb[1] + pl.n[2] * tb[2];
    // Double's rounding moves each normal component by at most about 2^-51 of its two terms,
    // which 2 |a| |c| bounds, and each dot product by 2^-52 of its terms: n . v is off by less
    // than 2^-50 2 |a| |c| |v|_1, with |d|_1 <= 3 max|d| and |tb|_1 <= sqrt(3) |tb|. The test
    // compares squares, from the edge lengths already at hand.
    d_bound = 36.0 * pl.ac2 * (max_d * max_d);
    tb_bound = 12.0 * pl.ac2 * (tb[0] * tb[0] + tb[1] * tb[1] + tb[2] * tb[2]);
  }
  SL_LANES_INLINE auto needs_care() const {
    if constexpr (std::is_same_v<Dv, double>)
      return d_bound > 0x1p48 * (den * den) || tb_bound > 0x1p48 * (num * num);
    else
      return (d_bound > 0x1p48 * (den * den)) | (tb_bound > 0x1p48 * (num * num));
  }
};

// t where the ray meets the triangle's plane through its corner `base`, in double, or NaN
// when the ray is parallel to it in double.
__attribute__((always_inline)) inline double plane_t(const Ray& r, const TrianglePlane& pl, const float* base) {
  const double tb[3] = {double(base[0]) - r.o[0], double(base[1]) - r.o[1], double(base[2]) - r.o[2]};
  const double d[3] = {r.d[0], r.d[1], r.d[2]};
  const PlaneTerms<double> terms(pl, tb, d, double(r.max_abs_d));
  double num = terms.num, den = terms.den;
  // Where num or den could lose more than 2^-26 of itself (a float t holds 2^-24), as on thin
  // slivers, grazing rays and origins very near the plane, all three are redone in twice the
  // precision, from exact edges and an exact base - o. (At 2^-20 the shadow rays leaving a
  // surface took that path on a fifth of their plane tests; at 2^-26, on none of the bench's.)
  // Fuzzer findings: an origin 5e-29 off the plane with base.x - o.x rounded in double got
  // t = 0 for a true 1; a sliver with corners at 1e22, 4e24 and 4e34 got n.z = 0 for a true
  // 5.2e25, which against d.z = 4e34 moved t by 1.2e-4.
  if (terms.needs_care())
    plane_terms_careful(r, pl.a_from, pl.c_from, pl.c_to, base, terms.d_bound, terms.tb_bound, num, den);
  if (den == 0.0) return std::numeric_limits<double>::quiet_NaN();
  return num / den;
}

// A first verdict on an any-hit test's t from the triangle's plane in float, with a forward
// error bound, so that most such tests need not make the plane in double (triangle_plane and
// plane_t, about 140 instructions with their checks): a shadow ray's own triangle (t just
// below 0, the origin offset off it) and a hit well inside [tmin, tmax]. Not for a closest-hit
// query: it needs the hit's t, so the double plane is made anyway for most of its tests.
//
// With n = (p1 - p0) x (p2 - p1), num = n . (base - o) and den = n . d, the true t is num / den
// for the exact values, whatever the two edges and the corner (plane_t's choices give the same
// t). Computed in float, each operation rounds by at most u = 2^-24 of its result, so (the
// usual forward analysis, the dot products' terms summed in any order) |n_k - n*_k| <= 4u m_k
// with m = |a| x |c| taken term by term (m_x = |a_y| |c_z| + |a_z| |c_y|), and |num - num*| <=
// 7u (|n| + m) . |base - o| <= 2^-19 m . |base - o| (m bounds |n| up to 4u; 2^-19 is more than
// twice 14.1u, and covers the few roundings in computing the bound itself); den alike with d,
// which is exact. A result that underflows is off by up to 2^-149 absolute: the 2^-120 terms
// cover that. plane_t's t lies within about 2^-25 of the true t (its careful paths keep num and
// den to 2^-26 of themselves), so where these bounds leave the comparisons certain, plane_t's t
// makes the same ones. NaN or an infinity anywhere fails every comparison, and the verdict is
// kUnsure: the double plane decides, as before.
enum class TVerdict { kOutside, kInside, kUnsure };

// The ray-independent part: n and m in lanes 0 to 2 (lane 3 is 0), from the corners read as
// four floats each (Tree::vertices has one float of padding).
struct FloatPlane {
  Float4 n, m;
};

inline Float4 load_point(const float* p) {
  Float4 v;
  std::memcpy(&v, p, sizeof v);
  return Float4(Int4(v) & Int4{-1, -1, -1, 0});
}

__attribute__((always_inline)) inline FloatPlane float_plane(const float* p0, const float* p1, const float* p2) {
  auto yzx = [](const Float4& v) { return __builtin_shufflevector(v, v, 1, 2, 0, 3); };
  auto zxy = [](const Float4& v) { return __builtin_shufflevector(v, v, 2, 0, 1, 3); };
  const Float4 q1 = load_point(p1);
  const Float4 a = q1 - load_point(p0), c = load_point(p2) - q1;
  const Float4 abs_a = fabs_lanes(a), abs_c = fabs_lanes(c);
  return FloatPlane{yzx(a) * zxy(c) - zxy(a) * yzx(c), yzx(abs_a) * zxy(abs_c) + zxy(abs_a) * yzx(abs_c)};
}

// The bound on num (dot = m . |base - o|, size = max |base - o|) or den (dot = m . |d|, size =
// max |d|): 2^-19 of dot, and the underflow floor from |v|_1 <= 3 size. For one ray (F = float)
// and for a packet's lanes (packet.h) alike.
template <class F>
SL_LANES_INLINE F plane_error_bound(const F& dot, const F& size) {
  return 0x1p-19f * dot + 0x1p-120f * (3.0f * size + 1.0f);
}

// 0 < lo_num / hi_den <= t <= hi_num / lo_den from |num|, |den| and their bounds, in double (each
// sum rounded by 2^-53 at most), the outer ends widened by 2^-20 for that and for plane_t's own
// error, and the comparisons quick_t_verdict decides by, without a division (the products are
// far from double's limits). Dv: double for one ray, Double2 for two lanes (packet.h).
template <class Dv>
struct TBounds {
  Dv lo_num, hi_num, lo_den, hi_den;
  SL_LANES_INLINE TBounds(const Dv& an, const Dv& en, const Dv& ad, const Dv& ed)
      : lo_num((an - en) * (1.0 - 0x1p-20)), hi_num((an + en) * (1.0 + 0x1p-20)), lo_den(ad - ed), hi_den(ad + ed) {}
  SL_LANES_INLINE auto beyond(const Dv& tmax) const { return lo_num > tmax * hi_den; }
  // Inside [tmin, tmax] as hit_after_edges tests it: the caller's bounds in its units (the
  // scaled tmin is at most the caller's), tmax, and below 2^66.
  SL_LANES_INLINE auto inside(const Dv& tmax, const Dv& t_unscale, const Dv& tmin_user, const Dv& tmax_user) const {
    if constexpr (std::is_same_v<Dv, double>)
      return lo_num * t_unscale >= tmin_user * hi_den && hi_num * t_unscale <= tmax_user * lo_den &&
             hi_num <= tmax * lo_den && hi_num <= 0x1p66 * lo_den;
    else
      return (lo_num * t_unscale >= tmin_user * hi_den) & (hi_num * t_unscale <= tmax_user * lo_den) &
             (hi_num <= tmax * lo_den) & (hi_num <= 0x1p66 * lo_den);
  }
};

// base_size: max |base - o| over the axes (EdgeValues::size), which bounds |base - o|_1 / 3.
__attribute__((always_inline)) inline TVerdict quick_t_verdict(const Ray& r, const FloatPlane& fp, const float* base,
                                                               float base_size, float tmin, float tmax) {
  const Float4 tb = load_point(base) - r.o4;
  // n . tb, n . d, m . |tb|, m . |d| in one register: the four products transposed and summed.
  const Float4 v0 = fp.n * tb, v1 = fp.n * r.d4, v2 = fp.m * fabs_lanes(tb), v3 = fp.m * fabs_lanes(r.d4);
  const Float4 t0 = __builtin_shufflevector(v0, v1, 0, 4, 1, 5), t1 = __builtin_shufflevector(v0, v1, 2, 6, 3, 7);
  const Float4 t2 = __builtin_shufflevector(v2, v3, 0, 4, 1, 5), t3 = __builtin_shufflevector(v2, v3, 2, 6, 3, 7);
  const Float4 dots = (__builtin_shufflevector(t0, t2, 0, 1, 4, 5) + __builtin_shufflevector(t0, t2, 2, 3, 6, 7)) +
                      __builtin_shufflevector(t1, t3, 0, 1, 4, 5);
  const float num = dots[0], den = dots[1];
  const float en = plane_error_bound(dots[2], base_size), ed = plane_error_bound(dots[3], r.max_abs_d);
  const float an = std::fabs(num), ad = std::fabs(den);
  if (!(an > en && ad > ed)) return TVerdict::kUnsure;  // a sign in doubt (or NaN)
  if ((num > 0.0f) != (den > 0.0f)) return tmin >= 0.0f ? TVerdict::kOutside : TVerdict::kUnsure;  // t < 0
  const TBounds<double> b(an, en, ad, ed);
  if (b.beyond(tmax)) return TVerdict::kOutside;
  if (b.inside(tmax, r.t_unscale, r.tmin_user, r.tmax_user)) return TVerdict::kInside;
  return TVerdict::kUnsure;
}

// The triangle's plane, made once on first use: the lanes of a packet that pass one
// triangle's edge test share it (on tiled camera rays most such groups are all eight lanes).
class LazyPlane {
 public:
  LazyPlane(const float* p0, const float* p1, const float* p2) : p0_(p0), p1_(p1), p2_(p2) {}
  const TrianglePlane& get() {
    if (!ready_) {
      plane_ = triangle_plane(p0_, p1_, p2_);
      ready_ = true;
    }
    return plane_;
  }
  // The float plane of quick_t_verdict, made once alike.
  const FloatPlane& get_float() {
    if (!float_ready_) {
      float_plane_ = float_plane(p0_, p1_, p2_);
      float_ready_ = true;
    }
    return float_plane_;
  }

 private:
  const float *p0_, *p1_, *p2_;
  bool ready_ = false, float_ready_ = false;
  TrianglePlane plane_;
  FloatPlane float_plane_;
};

struct TriangleHit {
  float t, u, v;  // t in the ray's scaled units; u, v weight vertices 1 and 2 (Embree's convention)
  float t_user;   // t in the caller's units (the direction it gave)
};

// What a triangle's edge test leaves for the rest of the hit test: the edge functions, which
// did not have opposite signs, and each corner's largest offset from the origin (the base of
// the plane's t is the nearest corner). intersect_triangle makes them for itself; the packet
// walk (packet.h) computes them lane by lane with the same float operations and hands them on.
struct EdgeValues {
  float U, V, W;
  float size[3];  // max(|ax|, |ay|, |az|) of corner c's offset from the origin
  bool unsure;    // exact edges: an edge function within its bound (read only then)
};

// EdgeValues for a packet's lanes at once, in its float vector type F; lane i is filled where
// lane i passed the edge test.
template <class F>
struct LaneEdges {
  F U, V, W, size[3];
  decltype(F{} < F{}) unsure;  // exact edges, in a packet (packet.h): lanes with an edge within its bound
  EdgeValues lane(int i) const {
    return EdgeValues{U[i], V[i], W[i], {size[0][i], size[1][i], size[2][i]}, unsure[i] != 0};
  }
};

// A corner's size, max(|x|, |y|, |z|) of its offset from the origin in the shear's axes: for a
// single ray (F = float) and for a packet's lanes alike.
template <class F>
SL_LANES_INLINE F corner_size(const F& x, const F& y, const F& z) {
  return max_lanes(fabs_lanes(x), max_lanes(fabs_lanes(y), fabs_lanes(z)));
}

// The watertight test's sheared corners and edge functions, from the corners' offsets to the
// origin in the shear's axes (kx, ky, kz). One expression, in one order of operations, for a
// single ray (F = float), a packet's lanes (packet.h) and a leaf's four triangles
// (leaf_filter.h), so that all three reject exactly alike.
template <class F>
struct EdgeFunctions {
  F x[3], y[3];  // the sheared corners: Ax, Bx, Cx and Ay, By, Cy
  F U, V, W;
  SL_LANES_INLINE EdgeFunctions(const F* ax, const F* ay, const F* az, const F& sx, const F& sy) {
    x[0] = ax[0] - sx * az[0], y[0] = ay[0] - sy * az[0];
    x[1] = ax[1] - sx * az[1], y[1] = ay[1] - sy * az[1];
    x[2] = ax[2] - sx * az[2], y[2] = ay[2] - sy * az[2];
    U = x[2] * y[1] - y[2] * x[1];
    V = x[0] * y[2] - y[0] * x[2];
    W = x[1] * y[0] - y[1] * x[0];
  }
  // The watertight test's first rejection: edge functions of opposite signs, whatever a zero
  // among them would become. For a single ray true where the triangle surely misses; for
  // lanes, the comparison's mask.
  SL_LANES_INLINE auto opposite_signs() const {
    const F zero{}, lo = min_lanes(U, min_lanes(V, W)), hi = max_lanes(U, max_lanes(V, W));
    if constexpr (std::is_same_v<F, float>)
      return lo < zero && hi > zero;  // &&: with & the random ray sets ran up to 0.3 % more instructions
    else
      return (lo < zero) & (hi > zero);
  }

  // Exact edges (the tree's exact_edges). The float edge functions are those of a ray sheared
  // with the rounded slopes sx, sy, from rounded offsets, so within a fraction of an ulp of an
  // edge their sign may not be the exact one of the caller's ray. These bound |U - U*|, U*
  // the same function of the exact offsets under the exact shear (whose sign is the exact
  // triple product's: exact_edge_sign). With u = 2^-24:
  // - each sheared coordinate x = ax - sx az is off by at most 5.3u mx, mx = |ax| + (|sx| +
  //   2^-126) |az| + 2^-100 (and my alike): the offsets and the product round by u each, the
  //   slope by u of itself or, below float's normal range, by 2^-150 absolutely (2^-126 |az| in
  //   mx: a fuzzer finding, a ray from y = -7e35 towards a vertex near 0 had sx = 8e-42), and
  //   2^-100 covers a product that underflows;
  // - U = x2 y1 - y2 x1 is then off by at most 8.5u (|x2| my1 + |y1| mx2 + |y2| mx1 + |x1| my2)
  //   plus terms of u^2, or 2^-149 per product that underflows.
  // With M = max(mx, my) of a corner and n = |x| + |y|, that sum is at most n2 M1 + n1 M2: half
  // the products, and the exact-edges trees traced 1.01x to 1.07x as fast (lib_ab, bench/README
  // "Exact edges"). M keeps each axis' own slope: a bound with max(|ax|, |ay|, |az|) for both
  // was as fast on camera rays but 0.70x on rays along an axis from far away, where |sx| |az|
  // is nothing and |az| everything. The bound takes 2^-20 = 16u, for room for its own
  // rounding, plus 2^-126. An overflow or a NaN makes it infinite or NaN, and the edge unsure.
  // The same operations for every F, so a single ray, a leaf's four triangles and a packet's
  // lanes decide alike.
  SL_LANES_INLINE void error_bounds(const F* ax, const F* ay, const F* az, const F& sx, const F& sy, F& bu, F& bv,
                                    F& bw) const {
    constexpr float kFloor = 0x1p-100f, kNormal = 0x1p-126f, k = 0x1p-20f;
    const F sx_abs = fabs_lanes(sx) + kNormal, sy_abs = fabs_lanes(sy) + kNormal;
    F m[3], n[3];
    for (int i = 0; i < 3; ++i) {
      const F az_abs = fabs_lanes(az[i]);
      m[i] = max_lanes(fabs_lanes(ax[i]) + sx_abs * az_abs, fabs_lanes(ay[i]) + sy_abs * az_abs) + kFloor;
      n[i] = fabs_lanes(x[i]) + fabs_lanes(y[i]);
    }
    bu = k * (n[2] * m[1] + n[1] * m[2]) + kNormal;
    bv = k * (n[0] * m[2] + n[2] * m[0]) + kNormal;
    bw = k * (n[1] * m[0] + n[0] * m[1]) + kNormal;
  }
  // opposite_signs for exact edges, from error_bounds: true (a lane's bit) only where one edge
  // function is surely negative and another surely positive, beyond their bounds; an edge
  // within its bound, or with a NaN, is left to hit_after_edges, which takes its exact sign.
  SL_LANES_INLINE auto surely_opposite_signs(const F& bu, const F& bv, const F& bw) const {
    const F zero{};
    if constexpr (std::is_same_v<F, float>) {
      const bool negative = (U + bu < zero) | (V + bv < zero) | (W + bw < zero);
      const bool positive = (U - bu > zero) | (V - bv > zero) | (W - bw > zero);
      return negative && positive;
    } else {
      return ((U + bu < zero) | (V + bv < zero) | (W + bw < zero)) & ((U - bu > zero) | (V - bv > zero) | (W - bw > zero));
    }
  }
  // The lanes with an edge function within its bound (or NaN): their sign is not sure.
  SL_LANES_INLINE auto unsure(const F& bu, const F& bv, const F& bw) const {
    const F zero{};
    const auto sure = ((U - bu > zero) | (U + bu < zero)) & ((V - bv > zero) | (V + bv < zero)) &
                      ((W - bw > zero) | (W + bw < zero));
    if constexpr (std::is_same_v<F, float>)
      return !sure;
    else
      return ~sure;
  }
  // The first rejection, for a single ray, a leaf's four triangles and a packet's lanes alike:
  // the float signs, or with kExact (exact edges) the sure ones; `unsure` gets the lanes (for a
  // single ray, whether) an edge lies within its bound, which hit_after_edges must settle (none
  // without kExact).
  template <bool kExact, class Mask>
  SL_LANES_INLINE auto misses(const F* ax, const F* ay, const F* az, const F& sx, const F& sy, Mask& unsure) const {
    if constexpr (!kExact) {
      unsure = Mask{};
      return opposite_signs();
    } else {
      F bu, bv, bw;
      error_bounds(ax, ay, az, sx, sy, bu, bv, bw);
      unsure = this->unsure(bu, bv, bw);
      return surely_opposite_signs(bu, bv, bw);
    }
  }
};

// The lanes' edge values that the rest of their tests go on from (hit_after_edges): the edge
// functions `e` and the sizes of the corners' offsets ax, ay, az they came from. For a packet's
// lanes (packet.h, may_hit) and a leaf's four triangles (leaf_filter.h, edge_misses4). Written
// out: as a loop the arrays went to memory (+1.5 to 3.3 % instructions on packets).
template <class F>
SL_LANES_INLINE void set_lane_edges(LaneEdges<F>& out, const EdgeFunctions<F>& e, const F* ax, const F* ay,
                                    const F* az, const decltype(F{} < F{})& unsure) {
  out.U = e.U, out.V = e.V, out.W = e.W;
  out.unsure = unsure;
  out.size[0] = corner_size(ax[0], ay[0], az[0]);
  out.size[1] = corner_size(ax[1], ay[1], az[1]);
  out.size[2] = corner_size(ax[2], ay[2], az[2]);
}

// A single ray's offsets of the corners from its origin in the shear's axes and their edge
// functions: intersect_triangle's first step, also redone by its rare paths.
struct ShearedCorners {
  float ax[3], ay[3], az[3];
  EdgeFunctions<float> edges;
  __attribute__((always_inline)) ShearedCorners(const Ray& r, const float* p0, const float* p1, const float* p2)
      : ax{p0[r.kx] - r.o[r.kx], p1[r.kx] - r.o[r.kx], p2[r.kx] - r.o[r.kx]},
        ay{p0[r.ky] - r.o[r.ky], p1[r.ky] - r.o[r.ky], p2[r.ky] - r.o[r.ky]},
        az{p0[r.kz] - r.o[r.kz], p1[r.kz] - r.o[r.kz], p2[r.kz] - r.o[r.kz]},
        edges(ax, ay, az, r.sx, r.sy) {}
};

// The exact sign of edge function `edge` (0: U, 1: V, 2: W) for exact edges. With the exact
// shear, U* = Cx By - Cy Bx = (C' x B') . d' / d'z, where C' = p2 - o and B' = p1 - o are in the
// shear's axes (kx, ky, kz) and d' likewise (V*: A' = p0 - o and C'; W*: B' and A'): a triple
// product of the caller's floats, here from the exact offsets and exact products (Expansion).
// Out of line and cold: only an edge within its rounding bound comes here.
__attribute__((noinline, cold)) inline int exact_edge_sign(const Ray& r, const float* p0, const float* p1,
                                                           const float* p2, int edge) {
  const float* first = edge == 0 ? p2 : edge == 1 ? p0 : p1;
  const float* second = edge == 0 ? p1 : edge == 1 ? p2 : p0;
  const int axis[3] = {r.kx, r.ky, r.kz};
  float f[3], g[3], o[3];
  for (int k = 0; k < 3; ++k) f[k] = first[axis[k]], g[k] = second[axis[k]], o[k] = r.o[axis[k]];
  TwoDoubles a[3], b[3];
  exact_sub3(f, o, a);
  exact_sub3(g, o, b);
  Expansion n[3], dot;
  exact_cross(a, b, n);
  for (int k = 0; k < 3; ++k) dot.add_scaled(n[k], double(r.d[axis[k]]));
  return r.d[r.kz] < 0.0f ? -dot.sign() : dot.sign();
}

// Exact edges: U, V, W (the float edge functions of the triangle) with their signs made exact;
// false where the signs then differ (a miss) or are all 0 (a ray in the triangle's plane, as a
// zero det is). An edge beyond its bound (EdgeFunctions::error_bounds) keeps its float value,
// whose sign is exact; one within it takes its exact sign, and its value becomes 0 where the
// float's sign is not that one (its size is below the bound anyway). Where the three then sum to
// 0 or beyond float's range (a sliver below float's resolution, or corners far off), they become
// the signs themselves, so the weights u, v stay in [0, 1].
__attribute__((noinline)) inline bool exact_edge_values(const Ray& r, const float* p0, const float* p1,
                                                       const float* p2, float& U, float& V, float& W) {
  const ShearedCorners s(r, p0, p1, p2);
  float bound[3];
  s.edges.error_bounds(s.ax, s.ay, s.az, r.sx, r.sy, bound[0], bound[1], bound[2]);
  float value[3] = {s.edges.U, s.edges.V, s.edges.W};
  int sign[3];
  for (int i = 0; i < 3; ++i) {
    if (value[i] - bound[i] > 0.0f) {
      sign[i] = 1;
    } else if (value[i] + bound[i] < 0.0f) {
      sign[i] = -1;
    } else {
      sign[i] = exact_edge_sign(r, p0, p1, p2, i);
      if (!(value[i] * float(sign[i]) > 0.0f)) value[i] = 0.0f;
    }
  }
  const bool negative = sign[0] < 0 || sign[1] < 0 || sign[2] < 0;
  const bool positive = sign[0] > 0 || sign[1] > 0 || sign[2] > 0;
  if (negative == positive) return false;  // opposite signs, or all 0
  const float det = value[0] + value[1] + value[2];
  if (det == 0.0f || !std::isfinite(det))
    for (int i = 0; i < 3; ++i) value[i] = float(sign[i]);
  U = value[0], V = value[1], W = value[2];
  return true;
}

// The rest of the hit test where the tree asks for the fast t (precise_t = 0): t from the
// triangle's plane in float, num / den with num = n . (base - o) and den = n . d, n the float
// normal of quick_t_verdict (float_plane) and base the corner nearest the origin, as the plane
// in double takes it; as Embree computes t. Hit or miss is still the edge functions'
// (watertight); only t, and so which of two nearly equal hits is nearer and whether a hit near
// tmin or tmax counts, carries float's rounding: about 2^-22 of t where the plane in double
// keeps 2^-25, and far more for rays that graze the plane or start next to it (bench/README.md
// measures both). Where float finds the ray parallel to the plane (den = 0), or t overflows,
// the watertight paper's t = (U Az + V Bz + W Cz) / det from the sheared corners stands in.
// The packets' lanes repeat these float operations in this order (fast_t_lanes, packet.h).
__attribute__((always_inline)) inline bool fast_t_hit(const Ray& r, const FloatPlane& fp, const float* base,
                                                     const float* p0, const float* p1, const float* p2, float U,
                                                     float V, float W, float det, float tmin, float tmax,
                                                     TriangleHit& hit) {
  const Float4 tb = load_point(base) - r.o4;
  const float num = (fp.n[0] * tb[0] + fp.n[1] * tb[1]) + fp.n[2] * tb[2];
  const float den = (fp.n[0] * r.d[0] + fp.n[1] * r.d[1]) + fp.n[2] * r.d[2];
  float t = num / den;
  if (!(std::fabs(t) < kInf)) {
    const int kz = r.kz;
    const float Az = r.sz * (p0[kz] - r.o[kz]), Bz = r.sz * (p1[kz] - r.o[kz]), Cz = r.sz * (p2[kz] - r.o[kz]);
    t = (U * Az + V * Bz + W * Cz) / det;
  }
  if (!(t >= tmin && t <= tmax && t <= 0x1p66f)) return false;  // NaN fails; 2^66: as hit_after_edges
  const double t_user = double(t) * r.t_unscale;
  if (!(t_user >= r.tmin_user && t_user <= r.tmax_user)) return false;
  hit.t = t;
  hit.t_user = float(t_user);
  hit.u = V / det;
  hit.v = W / det;
  return true;
}

// The hit test after the edge functions' first rejection: for t in [tmin, tmax]; returns true on
// a hit and fills `hit`, except where kNeedT is false (an any-hit query reads no t) and the
// float verdict (quick_t_verdict) already found one. `shared`, where not null, holds the
// triangle's planes for the lanes of a packet; else the test makes its own (a single ray pays
// nothing for a triangle its edge test rejects). Out of line: inlined into the packet walk it cost more than the call.
template <bool kNeedT>
__attribute__((noinline)) bool hit_after_edges(const Ray& r, const float* p0, const float* p1, const float* p2,
                                               EdgeValues e, float tmin, float tmax, TriangleHit& hit,
                                               LazyPlane* shared) {
  float U = e.U, V = e.V, W = e.W;
  if (r.exact_edges) {
    // Edges beyond their bounds, as the first look found them, keep their float values.
    if (e.unsure && !exact_edge_values(r, p0, p1, p2, U, V, W)) return false;
  } else if (lane_mask(Float4{U, V, W, 1.0f} == Float4{}) != 0u) {
    // Only a zero with no pair of opposite signs is left to decide: recomputed in double. (One
    // vector comparison: the three scalar ones, with their NaN checks, were 15 instructions.)
    const ShearedCorners s(r, p0, p1, p2);
    const float *x = s.edges.x, *y = s.edges.y;
    U = float(double(x[2]) * double(y[1]) - double(y[2]) * double(x[1]));
    V = float(double(x[0]) * double(y[2]) - double(y[0]) * double(x[2]));
    W = float(double(x[1]) * double(y[0]) - double(y[1]) * double(x[0]));
    if ((U < 0.0f || V < 0.0f || W < 0.0f) && (U > 0.0f || V > 0.0f || W > 0.0f)) return false;
  }
  const float det = U + V + W;
  if (det == 0.0f || !std::isfinite(det)) return false;
  // The edge functions decide hit or miss (watertight); t comes from the triangle's plane in
  // double. The paper's t = (U Az + V Bz + W Cz) / det cancels badly for rays that graze the
  // plane or start near it (errors up to 0.15 relative were measured); this runs only for
  // rays that passed the inside test.
  // The plane through the corner nearest the origin (largest offset component, from the
  // float offsets above): both the rounding of base - o and the error of the normal's direction
  // grow with |base - o|. (A fuzzer finding: a ray aimed at a vertex, running within 5e-29 of
  // the plane, lost that offset against a corner 6e-7 away and got t = 0 for a true 1.)
  const float s0 = e.size[0], s1 = e.size[1], s2 = e.size[2];
  const float* base = s0 <= s1 ? (s0 <= s2 ? p0 : p2) : (s1 <= s2 ? p1 : p2);
  if (r.fast_t)
    return fast_t_hit(r, shared ? shared->get_float() : float_plane(p0, p1, p2), base, p0, p1, p2, U, V, W, det, tmin,
                      tmax, hit);
  if constexpr (!kNeedT) {
    const FloatPlane fp = shared ? shared->get_float() : float_plane(p0, p1, p2);
    const TVerdict verdict = quick_t_verdict(r, fp, base, min_f(min_f(s0, s1), s2), tmin, tmax);
    if (verdict == TVerdict::kOutside) return false;
    if (verdict == TVerdict::kInside) return true;  // `hit` is left unset: the caller wants no t
  }
  TrianglePlane own;
  const TrianglePlane* plane = &own;
  if (shared)
    plane = &shared->get();
  else
    own = triangle_plane(p0, p1, p2);
  double t = plane_t(r, *plane, base);
  if (!std::isfinite(t)) {  // parallel in double although the edge test says it crosses: keep the paper's t
    const ShearedCorners s(r, p0, p1, p2);
    const float Az = r.sz * s.az[0], Bz = r.sz * s.az[1], Cz = r.sz * s.az[2];
    t = double(U * Az + V * Bz + W * Cz) / double(det);
  }
  if (!(t >= double(tmin) && t <= double(tmax))) return false;  // also rejects NaN
  // A true hit lies within 2 FLT_MAX of the origin along d's dominant axis, where setup_ray
  // scaled d to at least 2^63: its t is below 2^66. A larger t (the plane met far outside a
  // triangle that the float edge test accepted in numeric trouble) would become +inf below,
  // which sl_occluded took for a hit and sl_intersect did not (a fuzzer finding).
  if (!(t <= 0x1p66)) return false;
  const double t_user = t * r.t_unscale;
  if (!(t_user >= r.tmin_user && t_user <= r.tmax_user)) return false;
  hit.t = float(t);
  hit.t_user = float(t_user);
  hit.u = V / det;
  hit.v = W / det;
  return true;
}

// Hit test for t in [tmin, tmax]; returns true on a hit and fills `hit` (with kNeedT false, maybe
// not: hit_after_edges). kExact: the ray's exact_edges, as a template argument (TriangleTests).
template <bool kNeedT = true, bool kExact = false>
inline bool intersect_triangle(const Ray& r, const float* p0, const float* p1, const float* p2, float tmin,
                               float tmax, TriangleHit& hit) {
  const ShearedCorners s(r, p0, p1, p2);
  // The common miss costs one min/max test (hit_after_edges recomputes a zero with no pair of
  // opposite signs).
  bool unsure;
  if (s.edges.template misses<kExact>(s.ax, s.ay, s.az, r.sx, r.sy, unsure)) return false;
  const EdgeValues e{s.edges.U, s.edges.V, s.edges.W,
                     {corner_size(s.ax[0], s.ay[0], s.az[0]), corner_size(s.ax[1], s.ay[1], s.az[1]),
                      corner_size(s.ax[2], s.ay[2], s.az[2])},
                     unsure};
  return hit_after_edges<kNeedT>(r, p0, p1, p2, e, tmin, tmax, hit, nullptr);
}

}  // namespace sl
