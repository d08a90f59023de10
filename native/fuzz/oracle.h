// SPDX-License-Identifier: GPL-3.0-or-later
// Float64 brute-force oracle with an error margin for a float32 watertight ray/triangle test.
//
// Each (ray, triangle) pair gets a verdict: HIT or MISS when float32 arithmetic cannot change
// the answer, MAYBE when it can (the ray passes within the margin of an edge or vertex, grazes
// the plane, or t lies within the margin of tmin or tmax, or float32 over- or underflows).
// The margin is kMargin times a first-order bound on the rounding error of the watertight test
// (Woop, Benthin and Wald 2013) evaluated in float32; README.md explains it.
#ifndef SIGHTLINE_FUZZ_ORACLE_H
#define SIGHTLINE_FUZZ_ORACLE_H

#include <vector>

namespace fuzz {

constexpr double kMargin = 8.0;

enum Verdict { MISS = 0, MAYBE = 1, HIT = 2 };

struct TriangleVerdict {
  Verdict verdict = MISS;
  bool t_known = false;    // t and its error mean something (plane not grazed, no overflow)
  bool numeric_trouble = false;  // float32 may over- or underflow on this pair
  double t = 0, t_err = 0; // float64 t and the margin a float32 t may be off by
  double u = 0, v = 0, uv_err = 0;  // weights of vertices 1 and 2, and their margin
};

enum RayClass {
  RAY_NORMAL,     // the oracle applies
  RAY_MUST_MISS,  // zero or NaN direction, or tmin > tmax: documented to miss
  RAY_UNDEFINED,  // non-finite origin, infinite direction, NaN bound: only sanity checks
};

RayClass classify_ray(const float o[3], const float d[3], float tmin, float tmax);

// v0, v1, v2: the triangle's float32 vertices. A triangle with a NaN or Inf vertex is a MISS.
TriangleVerdict classify(const float o[3], const float d[3], float tmin, float tmax,
                         const float* v0, const float* v1, const float* v2);

struct RayOracle {
  RayClass ray_class = RAY_NORMAL;
  std::vector<TriangleVerdict> triangles;
  int sure_hits = 0, maybe_hits = 0;
  double closest_sure_t = 0;  // smallest t over sure hits (when sure_hits > 0)
  int closest_sure = -1;
};

RayOracle brute_force(const float o[3], const float d[3], float tmin, float tmax,
                      const std::vector<float>& vertices, const std::vector<int>& triangles);

}  // namespace fuzz

#endif
