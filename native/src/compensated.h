// SPDX-License-Identifier: GPL-3.0-or-later
// Error-free transformations in double (Knuth's two-sum, Dekker's split product) and a dot
// product of twice double's precision built on them (Ogita, Rump and Oishi's Dot2, 2005).
//
// They are the rare exact path of triangle.h's plane t: a ray that starts within double's
// rounding of a triangle's plane, measured against a corner far away, needs its offset kept.
// No FMA: the library is built for baseline x86-64 (and MinGW's software fma is not trusted);
// Dekker's split is exact under IEEE double with no contraction (-ffp-contract=off) as long as
// |a| < 2^996, far beyond any product of float32 values.
#pragma once

namespace sl {

struct TwoDoubles {
  double hi, lo;  // hi + lo exactly; |lo| <= ulp(hi) / 2
};

// a + b = s + err exactly (Knuth; no ordering of |a|, |b| needed).
inline TwoDoubles two_sum(double a, double b) {
  const double s = a + b;
  const double b_virtual = s - a;
  const double a_virtual = s - b_virtual;
  return {s, (a - a_virtual) + (b - b_virtual)};
}

// a = hi + lo with both halves of at most 26 significant bits (Veltkamp's split).
inline TwoDoubles split(double a) {
  const double c = 134217729.0 * a;  // 2^27 + 1
  const double hi = c - (c - a);
  return {hi, a - hi};
}

// a * b = p + err exactly (Dekker), barring underflow below 2^-969 (products of float32
// values and their differences stay far above it unless they are zero or denormal).
inline TwoDoubles two_product(double a, double b) {
  const double p = a * b;
  const TwoDoubles x = split(a), y = split(b);
  return {p, ((x.hi * y.hi - p) + x.hi * y.lo + x.lo * y.hi) + x.lo * y.lo};
}

// sum of (a_hi[k] + a_lo[k]) (b_hi[k] + b_lo[k]) for k < 3, as if computed in twice double's
// precision and rounded once: the products of the hi parts are exact (two_product) and summed
// with two_sum; the lo parts are small corrections, summed plainly (lo * lo left out).
inline double dot3_compensated(const double* a_hi, const double* a_lo, const double* b_hi, const double* b_lo) {
  TwoDoubles p = two_product(a_hi[0], b_hi[0]);
  double sum = p.hi, err = p.lo;
  for (int k = 1; k < 3; ++k) {
    const TwoDoubles q = two_product(a_hi[k], b_hi[k]);
    const TwoDoubles s = two_sum(sum, q.hi);
    sum = s.hi;
    err += s.lo + q.lo;
  }
  for (int k = 0; k < 3; ++k) err += a_hi[k] * b_lo[k] + a_lo[k] * b_hi[k];
  return sum + err;
}

// b - a per axis for float points, exactly as hi + lo (two_sum).
inline void exact_sub3(const float* b, const float* a, TwoDoubles out[3]) {
  for (int k = 0; k < 3; ++k) out[k] = two_sum(double(b[k]), -double(a[k]));
}

// (b - a) x (c - b) for float corners, from the exact edges (exact_sub3), each component as
// hi + lo to about 2^-106 of its two products (lo * lo terms left out).
inline void cross_compensated(const float* a, const float* b, const float* c, double n_hi[3], double n_lo[3]) {
  TwoDoubles u[3], v[3];  // u = b - a, v = c - b, exactly
  exact_sub3(b, a, u);
  exact_sub3(c, b, v);
  auto component = [&](int i, int j, int out) {  // u_i v_j - u_j v_i
    const TwoDoubles p = two_product(u[i].hi, v[j].hi), q = two_product(u[j].hi, v[i].hi);
    const TwoDoubles s = two_sum(p.hi, -q.hi);
    const double small = (u[i].hi * v[j].lo + u[i].lo * v[j].hi) - (u[j].hi * v[i].lo + u[j].lo * v[i].hi);
    const TwoDoubles n = two_sum(s.hi, s.lo + (p.lo - q.lo) + small);
    n_hi[out] = n.hi;
    n_lo[out] = n.lo;
  };
  component(1, 2, 0);
  component(2, 0, 1);
  component(0, 1, 2);
}

}  // namespace sl
