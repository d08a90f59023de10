// SPDX-License-Identifier: GPL-3.0-or-later
// The float64 oracle: every triangle is tested in double precision (Moller-Trumbore) with an
// error bound per test, so each ray gets a verdict that says how sure it is. Triangles are
// grouped along a Morton curve into boxes of 16 and super-boxes of 256 only to skip work: the
// boxes are padded so that no candidate within the error bound is ever skipped.
//
//   oracle DIR intersect|occluded THREADS
//
// DIR: V.f32, T.i32, and the rays in double: oO.f64, oD.f64, otmin.f64, otmax.f64, and
// optionally oskip.i32 (a triangle per ray to ignore, -1 for none).
// Writes oracle_t.f64 (nearest possible hit, inf if none), oracle_prim.i32, oracle_flag.u8:
//   1 = a hit that is certain, 2 = a hit that is possible (inside the error bound),
//   4 = at the nearest t the answer is uncertain, 8 = two or more triangles are hit at the
//   nearest t (a shared edge or vertex: one of them must be hit by a watertight test).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <thread>

#include "rayio.h"

struct Box { double lo[3], hi[3]; };

struct Tri { double a[3], e1[3], e2[3]; int id; };

static inline void cross(const double* a, const double* b, double* o) {
  o[0] = a[1] * b[2] - a[2] * b[1];
  o[1] = a[2] * b[0] - a[0] * b[2];
  o[2] = a[0] * b[1] - a[1] * b[0];
}
static inline double dot(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static inline double norm(const double* a) { return std::sqrt(dot(a, a)); }

static bool slab(const Box& b, const double* o, const double* d, double t0, double t1) {
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0) {
      if (o[k] < b.lo[k] || o[k] > b.hi[k]) return false;
      continue;
    }
    double inv = 1.0 / d[k];
    double ta = (b.lo[k] - o[k]) * inv, tb = (b.hi[k] - o[k]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

static uint32_t spread(uint32_t x) {
  x &= 0x3ff;
  x = (x | (x << 16)) & 0x30000ff;
  x = (x | (x << 8)) & 0x300f00f;
  x = (x | (x << 4)) & 0x30c30c3;
  x = (x | (x << 2)) & 0x9249249;
  return x;
}

struct Result { double t = INFINITY; int prim = -1; uint8_t flag = 0; };

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s DIR intersect|occluded THREADS\n", argv[0]);
    return 2;
  }
  std::string dir = argv[1], query = argv[2];
  bool any_hit = query == "occluded";
  int threads = std::atoi(argv[3]);
  if (threads < 1) threads = (int)std::max(1u, std::thread::hardware_concurrency());
  auto Vf = read_array<float>(dir + "/V.f32");
  auto Ti = read_array<int>(dir + "/T.i32");
  auto O = read_array<double>(dir + "/oO.f64");
  auto D = read_array<double>(dir + "/oD.f64");
  auto tmin = read_array<double>(dir + "/otmin.f64");
  auto tmax = read_array<double>(dir + "/otmax.f64");
  auto skip = read_array<int>(dir + "/oskip.i32", false);
  size_t nt = Ti.size() / 3, n = O.size() / 3;

  // Triangles in Morton order of their centroids; degenerate ones (NaN/Inf) are left out.
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < Vf.size(); ++i) {
    double x = Vf[i];
    if (std::isfinite(x)) { lo[i % 3] = std::min(lo[i % 3], x); hi[i % 3] = std::max(hi[i % 3], x); }
  }
  double extent = 0;
  for (int k = 0; k < 3; ++k) extent = std::max(extent, hi[k] - lo[k]);
  std::vector<Tri> tris;
  std::vector<uint32_t> code;
  for (size_t i = 0; i < nt; ++i) {
    Tri t;
    double p[3][3];
    bool finite = true;
    for (int v = 0; v < 3; ++v)
      for (int k = 0; k < 3; ++k) {
        p[v][k] = Vf[3 * (size_t)Ti[3 * i + v] + k];
        finite = finite && std::isfinite(p[v][k]);
      }
    if (!finite) continue;
    uint32_t c = 0;
    for (int k = 0; k < 3; ++k) {
      t.a[k] = p[0][k];
      t.e1[k] = p[1][k] - p[0][k];
      t.e2[k] = p[2][k] - p[0][k];
      double m = ((p[0][k] + p[1][k] + p[2][k]) / 3 - lo[k]) / (hi[k] - lo[k] + 1e-300);
      c |= spread((uint32_t)std::min(1023.0, std::max(0.0, m * 1023))) << k;
    }
    t.id = (int)i;
    tris.push_back(t);
    code.push_back(c);
  }
  std::vector<size_t> order(tris.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return code[a] < code[b]; });
  std::vector<Tri> sorted(tris.size());
  for (size_t i = 0; i < order.size(); ++i) sorted[i] = tris[order[i]];
  tris.swap(sorted);
  const size_t B = 16, S = 256;
  double pad = 1e-9 * extent + 1e-300;
  auto box_of = [&](size_t begin, size_t end) {
    Box b;
    for (int k = 0; k < 3; ++k) { b.lo[k] = INFINITY; b.hi[k] = -INFINITY; }
    for (size_t i = begin; i < end; ++i)
      for (int k = 0; k < 3; ++k) {
        const Tri& t = tris[i];
        double xs[3] = {t.a[k], t.a[k] + t.e1[k], t.a[k] + t.e2[k]};
        for (double x : xs) { b.lo[k] = std::min(b.lo[k], x); b.hi[k] = std::max(b.hi[k], x); }
      }
    for (int k = 0; k < 3; ++k) { b.lo[k] -= pad + 1e-12 * std::fabs(b.lo[k]); b.hi[k] += pad + 1e-12 * std::fabs(b.hi[k]); }
    return b;
  };
  std::vector<Box> small, big;
  for (size_t i = 0; i < tris.size(); i += B) small.push_back(box_of(i, std::min(tris.size(), i + B)));
  for (size_t i = 0; i < tris.size(); i += S) big.push_back(box_of(i, std::min(tris.size(), i + S)));

  std::vector<Result> results(n);
  std::atomic<size_t> next{0};
  auto worker = [&]() {
    for (;;) {
      size_t r = next.fetch_add(64);
      if (r >= n) return;
      size_t r_end = std::min(n, r + 64);
      for (; r < r_end; ++r) {
        const double* o = &O[3 * r];
        const double* d = &D[3 * r];
        double t0 = tmin[r], t1 = tmax[r];
        int skip_id = skip.empty() ? -1 : skip[r];
        Result res;
        double dn = norm(d);
        double best_sure = INFINITY;
        bool done = false;
        if (!(dn > 0) || !std::isfinite(dn) || !(t0 <= t1)) { results[r] = res; continue; }
        for (size_t s = 0; s < big.size() && !done; ++s) {
          double reach = std::min(t1, res.t) * (1 + 1e-9) + 1e-300;
          double tpad = 1e-9 * extent / dn;
          if (!slab(big[s], o, d, t0 - tpad - std::fabs(t0) * 1e-9, reach + tpad)) continue;
          for (size_t b = s * (S / B); b < std::min(small.size(), (s + 1) * (S / B)) && !done; ++b) {
            reach = std::min(t1, res.t) * (1 + 1e-9) + 1e-300;
            if (!slab(small[b], o, d, t0 - tpad - std::fabs(t0) * 1e-9, reach + tpad)) continue;
            for (size_t i = b * B; i < std::min(tris.size(), (b + 1) * B); ++i) {
              const Tri& tr = tris[i];
              if (tr.id == skip_id) continue;
              double pvec[3], qvec[3], tvec[3];
              cross(d, tr.e2, pvec);
              double det = dot(tr.e1, pvec);
              double n1 = norm(tr.e1), n2 = norm(tr.e2);
              if (!(std::fabs(det) > 1e-14 * n1 * n2 * dn)) continue;  // parallel or degenerate
              for (int k = 0; k < 3; ++k) tvec[k] = o[k] - tr.a[k];
              cross(tvec, tr.e1, qvec);
              double inv = 1.0 / det;
              double u = dot(tvec, pvec) * inv, v = dot(d, qvec) * inv, t = dot(tr.e2, qvec) * inv;
              double nt_ = norm(tvec), nq = norm(qvec);
              // error bounds, about 1000 times the worst rounding of each dot product
              double eu = 1e-13 * nt_ * norm(pvec) / std::fabs(det);
              double ev = 1e-13 * dn * nq / std::fabs(det);
              double et = 1e-13 * n2 * nq / std::fabs(det) + 1e-13 * std::fabs(t);
              double w = 1 - u - v, ew = eu + ev + 1e-15;
              bool maybe = u >= -eu && v >= -ev && w >= -ew && t >= t0 - et && t <= t1 + et;
              if (!maybe) continue;
              bool sure = u > eu && v > ev && w > ew && t > t0 + et && t < t1 - et;
              res.flag |= 2;
              if (sure) { res.flag |= 1; best_sure = std::min(best_sure, t); }
              double close = 1e-7 * std::fabs(t) + et;
              if (t < res.t - close) {
                res.t = t; res.prim = tr.id;
                res.flag &= ~8;
              } else if (std::fabs(t - res.t) <= close) {
                res.flag |= 8;
                if (t < res.t) { res.t = t; res.prim = tr.id; }
              }
              if (any_hit && sure) { done = true; break; }
            }
          }
        }
        // the nearest hit is uncertain unless a certain hit lies at that t
        if (res.prim >= 0 && !(best_sure <= res.t + 1e-7 * std::fabs(res.t) + 1e-300)) res.flag |= 4;
        results[r] = res;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < threads; ++k) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  std::vector<double> out_t(n);
  std::vector<int> out_p(n);
  std::vector<uint8_t> out_f(n);
  for (size_t i = 0; i < n; ++i) { out_t[i] = results[i].t; out_p[i] = results[i].prim; out_f[i] = results[i].flag; }
  write_array(dir + "/oracle_t.f64", out_t);
  write_array(dir + "/oracle_prim.i32", out_p);
  write_array(dir + "/oracle_flag.u8", out_f);
  return 0;
}
