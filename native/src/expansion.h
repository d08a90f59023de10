// SPDX-License-Identifier: GPL-3.0-or-later
// Exact sums of double products as floating-point expansions (Shewchuk, "Adaptive precision
// floating-point arithmetic and fast robust geometric predicates", 1997): a value held as a
// sum of doubles whose bits do not overlap, in increasing magnitude, grown one double at a
// time with the error-free two_sum, so nothing is ever rounded away.
//
// The last resort of triangle.h's plane t, where even twice double's precision cancels away:
// a plane nearly along the ray through corners 1e30 from it, met within a unit of the origin
// (a fuzzer finding), leaves 30 digits of cancellation in n . (base - o); and the exact sign of
// an edge function for exact edges (exact_edge_sign).
#pragma once

#include "compensated.h"

namespace sl {

class Expansion {
 public:
  // Room for the plane t's largest sum: 3 axes x 16 normal terms x 2 halves x 2 product
  // halves = 192 doubles, each adding at most one component.
  static constexpr int kCapacity = 192;

  // this += b, exactly (Shewchuk's Grow-Expansion with zero elimination, in place: component
  // i is written only after it was read).
  void add(double b) {
    double q = b;
    int kept = 0;
    for (int i = 0; i < size_; ++i) {
      const TwoDoubles s = two_sum(q, c_[i]);
      q = s.hi;
      if (s.lo != 0.0) c_[kept++] = s.lo;
    }
    if (q != 0.0 || kept == 0) c_[kept++] = q;
    size_ = kept;
  }
  // this += a * b, exactly (two_product's two halves).
  void add_product(double a, double b) {
    const TwoDoubles p = two_product(a, b);
    add(p.lo);
    add(p.hi);
  }
  // this += sign * x * y for x, y each exactly hi + lo (the four products), exactly.
  void add_product(const TwoDoubles& x, const TwoDoubles& y, double sign) {
    for (double xp : {x.hi, x.lo})
      for (double yp : {y.hi, y.lo}) add_product(sign * xp, yp);
  }
  // this += e * b, exactly, term by term.
  void add_scaled(const Expansion& e, double b) {
    for (int i = 0; i < e.size_; ++i) add_product(e.c_[i], b);
  }
  // The exact sign of the value: its largest component's (the components do not overlap).
  int sign() const { return size_ == 0 ? 0 : (c_[size_ - 1] > 0.0) - (c_[size_ - 1] < 0.0); }
  // The value rounded to about one unit in the last place: the components summed from the
  // smallest up (the largest alone is already within an ulp of the whole).
  double estimate() const {
    double s = 0.0;
    for (int i = 0; i < size_; ++i) s += c_[i];
    return s;
  }

 private:
  double c_[kCapacity + 1];  // one more: a full expansion plus the carry of one add
  int size_ = 0;
};

}  // namespace sl
