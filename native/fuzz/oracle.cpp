// SPDX-License-Identifier: GPL-3.0-or-later
#include "oracle.h"

#include <algorithm>
#include <cmath>

namespace fuzz {
namespace {

constexpr double kEps = 0x1p-24;        // float32 unit roundoff
constexpr double kTiny = 0x1p-145;      // absolute rounding of float32 products near underflow
constexpr double kDenormal = 0x1p-149;  // spacing of float32 denormals
constexpr double kOverflow = 1e36;      // float32 products beyond this may overflow
constexpr double kUnderflowDet = 0x1p-120;

bool finite3(const float* p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

struct Sheared {
  double x, y, z;           // vertex relative to the origin in the ray's sheared frame
  double ex, ey, ez;        // float32 error bounds of x, y, z
};

}  // namespace

RayClass classify_ray(const float o[3], const float d[3], float tmin, float tmax) {
  bool nan_dir = std::isnan(d[0]) || std::isnan(d[1]) || std::isnan(d[2]);
  bool zero_dir = d[0] == 0 && d[1] == 0 && d[2] == 0;
  if (nan_dir || zero_dir) return RAY_MUST_MISS;
  if (!std::isnan(tmin) && !std::isnan(tmax) && tmin > tmax) return RAY_MUST_MISS;
  if (!finite3(o) || !finite3(d) || std::isnan(tmin) || std::isnan(tmax)) return RAY_UNDEFINED;
  return RAY_NORMAL;
}

namespace {

// The verdict in the shear frame whose z' axis is kz.
TriangleVerdict classify_in_frame(const float o[3], const float d[3], float tmin, float tmax,
                                  const float* v0, const float* v1, const float* v2, int kz) {
  TriangleVerdict out;
  int kx = (kz + 1) % 3, ky = (kx + 1) % 3;
  double dz = d[kz];
  double sx = d[kx] / dz, sy = d[ky] / dz, sz = 1.0 / dz;
  // Shear factors may be float32 denormals: their error is absolute as well as relative.
  double esx = kEps * std::fabs(sx) + kDenormal, esy = kEps * std::fabs(sy) + kDenormal;
  double esz = kEps * std::fabs(sz) + kDenormal;

  if (std::fabs(sz) > kOverflow || std::fabs(sx) > kOverflow || std::fabs(sy) > kOverflow) {
    out.verdict = MAYBE;  // a denormal direction: 1/d overflows float32
    out.numeric_trouble = true;
    return out;
  }
  const float* p[3] = {v0, v1, v2};
  Sheared s[3];
  double intermediate = 0;
  for (int i = 0; i < 3; ++i) {
    double ax = double(p[i][kx]) - o[kx], ay = double(p[i][ky]) - o[ky], az = double(p[i][kz]) - o[kz];
    double mx = std::fabs(double(p[i][kx])) + std::fabs(double(o[kx]));
    double my = std::fabs(double(p[i][ky])) + std::fabs(double(o[ky]));
    double mz = std::fabs(double(p[i][kz])) + std::fabs(double(o[kz]));
    s[i].x = ax - sx * az;
    s[i].y = ay - sy * az;
    s[i].z = sz * az;
    s[i].ex = 4 * kEps * mx + 4 * esx * mz + 2 * kDenormal;
    s[i].ey = 4 * kEps * my + 4 * esy * mz + 2 * kDenormal;
    s[i].ez = 3 * esz * mz + 2 * kDenormal;
    // Intermediates beyond float32 range (p - o, the sheared coordinates) overflow.
    intermediate = std::max({intermediate, std::fabs(ax), std::fabs(ay), std::fabs(az), std::fabs(s[i].x),
                             std::fabs(s[i].y), std::fabs(s[i].z), std::fabs(sx * az), std::fabs(sy * az)});
  }
  // Edge functions: e[0] = U (weight of vertex 0), e[1] = V, e[2] = W.
  double e[3], err[3], largest = intermediate;
  for (int i = 0; i < 3; ++i) {
    const Sheared& b = s[(i + 1) % 3];
    const Sheared& c = s[(i + 2) % 3];
    double p1 = b.x * c.y, p2 = b.y * c.x;
    e[i] = p1 - p2;
    err[i] = b.ex * std::fabs(c.y) + std::fabs(b.x) * c.ey + b.ey * std::fabs(c.x) +
             std::fabs(b.y) * c.ex + 2 * (b.ex * c.ey + b.ey * c.ex) +
             2 * kEps * (std::fabs(p1) + std::fabs(p2)) + kTiny;
    largest = std::max({largest, std::fabs(p1), std::fabs(p2)});
  }
  int positive = 0, negative = 0;
  for (int i = 0; i < 3; ++i) {
    if (e[i] > kMargin * err[i]) ++positive;
    if (e[i] < -kMargin * err[i]) ++negative;
  }
  if (largest > kOverflow) {
    out.verdict = MAYBE;
    out.numeric_trouble = true;
    return out;
  }
  if (positive && negative) return out;  // clearly outside an edge

  double det = e[0] + e[1] + e[2];
  double det_err = err[0] + err[1] + err[2] + 2 * kEps * (std::fabs(e[0]) + std::fabs(e[1]) + std::fabs(e[2]));
  if (std::fabs(det) <= kMargin * det_err || std::fabs(det) < kUnderflowDet) {
    out.verdict = MAYBE;  // grazing, degenerate in float32, or underflowing
    out.numeric_trouble = std::fabs(det) < kUnderflowDet;
    return out;
  }
  double T = 0, T_err = kTiny, T_largest = 0;
  for (int i = 0; i < 3; ++i) {
    T += e[i] * s[i].z;
    T_err += err[i] * std::fabs(s[i].z) + std::fabs(e[i]) * s[i].ez + 3 * kEps * std::fabs(e[i] * s[i].z);
    T_largest = std::max(T_largest, std::fabs(e[i] * s[i].z));
  }
  double t = T / det;
  out.t_known = T_largest < kOverflow && std::fabs(t) < kOverflow;
  out.t = t;
  // Plus the position error of the hit point itself (float32 coordinates), as a t: the
  // library may compute t another way (its t comes from the triangle's plane in double).
  double reach = 0, dmax = std::max({std::fabs(double(d[0])), std::fabs(double(d[1])), std::fabs(double(d[2]))});
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) reach = std::max(reach, std::fabs(double(p[i][k]) - o[k]));
  out.t_err = kMargin * ((T_err + std::fabs(t) * det_err) / std::fabs(det) + 2 * kEps * std::fabs(t) +
                         kEps * reach / dmax);
  out.u = e[1] / det;
  out.v = e[2] / det;
  out.uv_err = kMargin * ((std::max(err[1], err[2]) + std::max(std::fabs(out.u), std::fabs(out.v)) * det_err) /
                              std::fabs(det) + 2 * kEps);
  if (!out.t_known) {
    out.verdict = MAYBE;
    out.numeric_trouble = true;
    return out;
  }
  bool clearly_in = t - out.t_err >= tmin && t + out.t_err <= tmax;
  bool clearly_out = t + out.t_err < tmin || t - out.t_err > tmax;
  if (clearly_out) return out;
  bool inside = positive == 3 || negative == 3;
  out.verdict = (inside && clearly_in) ? HIT : MAYBE;
  return out;
}

}  // namespace

// Zero area as far as float64 can tell: edges from the float32 corners, rounded to double,
// have an exactly zero cross product. A long sliver with one corner 1e16 times farther out
// than its width looks like that. The library may count such triangles as degenerate.
bool zero_area_in_double(const float* a, const float* b, const float* c) {
  double e1[3], e2[3];
  for (int k = 0; k < 3; ++k) {
    e1[k] = double(b[k]) - a[k];
    e2[k] = double(c[k]) - a[k];
  }
  return e1[1] * e2[2] - e1[2] * e2[1] == 0 && e1[2] * e2[0] - e1[0] * e2[2] == 0 &&
         e1[0] * e2[1] - e1[1] * e2[0] == 0;
}

TriangleVerdict classify(const float o[3], const float d[3], float tmin, float tmax,
                         const float* v0, const float* v1, const float* v2) {
  if (!finite3(v0) || !finite3(v1) || !finite3(v2)) return TriangleVerdict{};  // documented: never hit
  if (zero_area_in_double(v0, v1, v2)) {
    TriangleVerdict maybe;
    maybe.verdict = MAYBE;
    maybe.numeric_trouble = true;
    return maybe;
  }
  // The watertight test shears along the dominant axis of d. Rounding depends on that
  // choice, and ties may go either way, so judge in every frame a tie allows: the pair is
  // HIT or MISS only if all of them agree.
  double largest = std::max({std::fabs(double(d[0])), std::fabs(double(d[1])), std::fabs(double(d[2]))});
  TriangleVerdict out;
  bool first = true;
  for (int kz = 0; kz < 3; ++kz) {
    if (std::fabs(double(d[kz])) != largest) continue;
    TriangleVerdict f = classify_in_frame(o, d, tmin, tmax, v0, v1, v2, kz);
    if (first) {
      out = f;
      first = false;
      continue;
    }
    if (f.verdict != out.verdict) out.verdict = MAYBE;
    out.numeric_trouble |= f.numeric_trouble;
    out.t_known &= f.t_known;
    out.t_err = std::max(out.t_err, f.t_err);
    out.uv_err = std::max(out.uv_err, f.uv_err);
  }
  return out;
}

RayOracle brute_force(const float o[3], const float d[3], float tmin, float tmax,
                      const std::vector<float>& vertices, const std::vector<int>& triangles) {
  RayOracle r;
  r.ray_class = classify_ray(o, d, tmin, tmax);
  size_t m = triangles.size() / 3;
  r.triangles.resize(m);
  for (size_t i = 0; i < m; ++i) {
    TriangleVerdict& tv = r.triangles[i];
    const float* v0 = &vertices[3 * size_t(triangles[3 * i])];
    const float* v1 = &vertices[3 * size_t(triangles[3 * i + 1])];
    const float* v2 = &vertices[3 * size_t(triangles[3 * i + 2])];
    if (r.ray_class == RAY_NORMAL) {
      tv = classify(o, d, tmin, tmax, v0, v1, v2);
    } else if (r.ray_class == RAY_UNDEFINED && finite3(v0) && finite3(v1) && finite3(v2)) {
      tv.verdict = MAYBE;
    }
    if (tv.verdict == HIT) {
      if (r.sure_hits == 0 || tv.t < r.closest_sure_t) {
        r.closest_sure_t = tv.t;
        r.closest_sure = int(i);
      }
      ++r.sure_hits;
    } else if (tv.verdict == MAYBE) {
      ++r.maybe_hits;
    }
  }
  return r;
}

}  // namespace fuzz
