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

#include "common.h"

namespace sl {

struct Ray {
  float o[3];
  float d[3];
  float inv_d[3];  // 1/d per axis, +-inf where d is +-0 (the sign of zero is kept)
  float tmin, tmax;
  float max_abs_o, max_abs_d;  // scale of o and d, for TA_B's rounding bounds
  float moving[3];             // 1 where d[k] != 0, else 0 (o[k] + t d[k] is then exact)
  double t_unscale;            // d is scaled by it, tmin, tmax divided; a found t is multiplied by it
  double tmin_user, tmax_user; // the caller's bounds, which a hit must meet exactly
  // Watertight shear: kz is the dominant axis of d; kx, ky follow it (swapped when d[kz] < 0
  // to keep the winding).
  int kx, ky, kz;
  float sx, sy, sz;
};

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
  if (!finite3(o) || !(tmin <= tmax)) return false;
  if (!finite3(d_in)) return false;
  const float m = std::fmax(std::fabs(d_in[0]), std::fmax(std::fabs(d_in[1]), std::fabs(d_in[2])));
  if (m == 0.0f) return false;
  int e = 0;
  std::frexp(m, &e);
  const double scale = std::ldexp(1.0, 64 - e);  // d is multiplied, every t divided, by it
  float d[3];
  for (int k = 0; k < 3; ++k) d[k] = float(double(d_in[k]) * scale);
  r.t_unscale = scale;
  for (int k = 0; k < 3; ++k) {
    r.o[k] = o[k];
    r.d[k] = d[k];
    r.inv_d[k] = 1.0f / d[k];
    r.moving[k] = d[k] != 0.0f ? 1.0f : 0.0f;
  }
  // The scaled bounds are rounded outward (they only prune); a hit is accepted against the
  // caller's own bounds, in double, so a tmin that underflows when scaled still holds.
  r.tmin_user = tmin;
  r.tmax_user = tmax;
  const double lo = double(tmin) / scale, hi = double(tmax) / scale;
  r.tmin = float(lo);
  if (double(r.tmin) > lo) r.tmin = std::nextafter(r.tmin, -kInf);
  r.tmax = float(hi);
  if (double(r.tmax) < hi) r.tmax = std::nextafter(r.tmax, kInf);
  r.max_abs_o = std::fmax(std::fabs(o[0]), std::fmax(std::fabs(o[1]), std::fabs(o[2])));
  r.max_abs_d = std::fmax(std::fabs(d[0]), std::fmax(std::fabs(d[1]), std::fabs(d[2])));
  float ax = std::fabs(d[0]), ay = std::fabs(d[1]), az = std::fabs(d[2]);
  int kz = (ax > ay) ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2);
  int kx = (kz + 1) % 3, ky = (kx + 1) % 3;
  if (d[kz] < 0.0f) {
    int tmp = kx;
    kx = ky;
    ky = tmp;
  }
  r.kx = kx;
  r.ky = ky;
  r.kz = kz;
  r.sx = d[kx] / d[kz];
  r.sy = d[ky] / d[kz];
  r.sz = 1.0f / d[kz];
  return true;
}

struct TriangleHit {
  float t, u, v;  // t in the ray's scaled units; u, v weight vertices 1 and 2 (Embree's convention)
  float t_user;   // t in the caller's units (the direction it gave)
};

// Hit test for t in [tmin, tmax]; fills `hit` and returns true on a hit.
inline bool intersect_triangle(const Ray& r, const float* p0, const float* p1, const float* p2, float tmin,
                               float tmax, TriangleHit& hit) {
  const int kx = r.kx, ky = r.ky, kz = r.kz;
  const float ax0 = p0[kx] - r.o[kx], ay0 = p0[ky] - r.o[ky], az0 = p0[kz] - r.o[kz];
  const float ax1 = p1[kx] - r.o[kx], ay1 = p1[ky] - r.o[ky], az1 = p1[kz] - r.o[kz];
  const float ax2 = p2[kx] - r.o[kx], ay2 = p2[ky] - r.o[ky], az2 = p2[kz] - r.o[kz];
  const float Ax = ax0 - r.sx * az0, Ay = ay0 - r.sy * az0;
  const float Bx = ax1 - r.sx * az1, By = ay1 - r.sy * az1;
  const float Cx = ax2 - r.sx * az2, Cy = ay2 - r.sy * az2;
  float U = Cx * By - Cy * Bx;
  float V = Ax * Cy - Ay * Cx;
  float W = Bx * Ay - By * Ax;
  // Signs that already differ reject whatever a zero among them would become, so the common
  // miss costs one min/max test; only a zero with no such pair is recomputed in double.
  if (min_f(U, min_f(V, W)) < 0.0f && max_f(U, max_f(V, W)) > 0.0f) return false;
  if (U == 0.0f || V == 0.0f || W == 0.0f) {
    U = float(double(Cx) * double(By) - double(Cy) * double(Bx));
    V = float(double(Ax) * double(Cy) - double(Ay) * double(Cx));
    W = float(double(Bx) * double(Ay) - double(By) * double(Ax));
    if ((U < 0.0f || V < 0.0f || W < 0.0f) && (U > 0.0f || V > 0.0f || W > 0.0f)) return false;
  }
  const float det = U + V + W;
  if (det == 0.0f || !std::isfinite(det)) return false;
  // The edge functions decide hit or miss (watertight); t comes from the triangle's plane in
  // double. The paper's t = (U Az + V Bz + W Cz) / det cancels badly for rays that graze the
  // plane or start near it (errors up to 0.15 relative were measured); this runs only for
  // rays that passed the inside test.
  double t;
  {
    // The plane's normal from the two shorter edges (they meet at the corner opposite the
    // longest), so a sliver with one far corner keeps its small side: with e1 x e2 taken
    // from the far corner the fuzzer found t = 0 for a true 0.998.
    const float* q[3] = {p0, p1, p2};
    double e[3][3], len[3];
    for (int i = 0; i < 3; ++i) {  // e[i] = q[i+1] - q[i]
      const float* a = q[i];
      const float* b = q[(i + 1) % 3];
      for (int k = 0; k < 3; ++k) e[i][k] = double(b[k]) - double(a[k]);
      len[i] = e[i][0] * e[i][0] + e[i][1] * e[i][1] + e[i][2] * e[i][2];
    }
    const int longest = (len[0] >= len[1]) ? (len[0] >= len[2] ? 0 : 2) : (len[1] >= len[2] ? 1 : 2);
    const int i1 = (longest + 1) % 3, i2 = (longest + 2) % 3;  // the other two, meeting at q[i2]
    const double* a = e[i1];  // q[i1] -> q[i2]
    const double* c = e[i2];  // q[i2] -> q[i1 + 2 = longest]
    const double nx = a[1] * c[2] - a[2] * c[1], ny = a[2] * c[0] - a[0] * c[2], nz = a[0] * c[1] - a[1] * c[0];
    const float* base = q[i2];
    const double den = nx * r.d[0] + ny * r.d[1] + nz * r.d[2];
    const double num = nx * (double(base[0]) - r.o[0]) + ny * (double(base[1]) - r.o[1]) + nz * (double(base[2]) - r.o[2]);
    if (den != 0.0 && std::isfinite(num / den)) {
      t = num / den;
    } else {  // parallel in double although the edge test says it crosses: keep the paper's t
      const float Az = r.sz * az0, Bz = r.sz * az1, Cz = r.sz * az2;
      t = double(U * Az + V * Bz + W * Cz) / double(det);
    }
  }
  if (!(t >= double(tmin) && t <= double(tmax))) return false;  // also rejects NaN
  const double t_user = t * r.t_unscale;
  if (!(t_user >= r.tmin_user && t_user <= r.tmax_user)) return false;
  hit.t = float(t);
  hit.t_user = float(t_user);
  hit.u = V / det;
  hit.v = W / det;
  return true;
}

}  // namespace sl
