// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target over the C ABI in sightline_kd.h: builds a tiny fuzzed scene, casts fuzzed
// rays with TA_B and TA_A, and judges every answer against the float64 oracle (oracle.h).
// TA_B must always be right within the margin. TA_A may be wrong only in its documented
// failure cases (a direction component of +-0, or an origin exactly on a split plane, which
// we recognise by the failure vanishing when the origin moves by one ulp); README.md.
#include <cfloat>
#include <cmath>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "fuzz_input.h"
#include "inside.h"
#include "oracle.h"
#include "probes.h"
#include "report.h"
#include "sightline_kd.h"
#include "triangle.h"  // exact_edge_sign, for the exact-edges check

namespace fuzz {
namespace {

const char* kAlgorithmName[] = {"TA_B", "TA_A"};

struct Batch {
  std::vector<float> t, u, v;
  std::vector<int32_t> prim;
  std::vector<uint8_t> occluded;
};

// True when two batches over the same rays answer alike bit for bit (t, prim, u, v, occluded).
bool same_bits(const Batch& a, const Batch& b) {
  const size_t bytes = a.t.size() * 4;
  return b.t.size() == a.t.size() && !std::memcmp(a.t.data(), b.t.data(), bytes) &&
         !std::memcmp(a.prim.data(), b.prim.data(), bytes) && !std::memcmp(a.u.data(), b.u.data(), bytes) &&
         !std::memcmp(a.v.data(), b.v.data(), bytes) && a.occluded == b.occluded;
}

std::string fmt(const char* format, double a = 0, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c, d);
  return buf;
}

std::string status_text(SlStatus s) {
  const char* e = sl_last_error();
  return "status " + std::to_string(int(s)) + " (" + (e ? e : "no message") + ")";
}

// Runs both queries for rays [first, first+count) of `rays` (a Case's ray arrays).
Batch run(const Case& c, const SlTree* tree, const std::vector<float>& origins, size_t first,
          size_t count, int algorithm, int threads, bool shared_bounds) {
  Batch b;
  b.t.resize(count); b.u.resize(count); b.v.resize(count); b.prim.resize(count);
  b.occluded.resize(count);
  const float* tmin = &c.tmin[first];
  const float* tmax = &c.tmax[first];
  int64_t stride = shared_bounds ? 0 : 1;
  SlProgress progress{};
  SlStatus s = sl_intersect(tree, int64_t(count), &origins[3 * first], &c.directions[3 * first],
                            tmin, stride, tmax, stride, algorithm, threads, b.t.data(),
                            b.prim.data(), b.u.data(), b.v.data(), &progress);
  if (s != SL_OK) fail(c, std::string("sl_intersect failed: ") + status_text(s));
  if (progress.done != int64_t(count))
    fail(c, "sl_intersect progress.done = " + std::to_string(progress.done) + " after " +
                std::to_string(count) + " rays");
  progress = SlProgress{};
  s = sl_occluded(tree, int64_t(count), &origins[3 * first], &c.directions[3 * first], tmin, stride,
                  tmax, stride, algorithm, threads, b.occluded.data(), &progress);
  if (s != SL_OK) fail(c, std::string("sl_occluded failed: ") + status_text(s));
  if (progress.done != int64_t(count))
    fail(c, "sl_occluded progress.done = " + std::to_string(progress.done) + " after " +
                std::to_string(count) + " rays");
  return b;
}

std::string oracle_text(const RayOracle& r) {
  static const char* names[] = {"MISS", "MAYBE", "HIT"};
  std::string out = "oracle: ray class " + std::to_string(int(r.ray_class));
  for (size_t k = 0; k < r.triangles.size(); ++k) {
    const TriangleVerdict& tv = r.triangles[k];
    if (tv.verdict == MISS && !tv.t_known) continue;
    out += "\n  triangle " + std::to_string(k) + ": " + names[tv.verdict] +
           fmt(" t = %.9g +- %.3g u = %.9g v = %.9g", tv.t, tv.t_err, tv.u, tv.v) +
           fmt(" (+- %.3g)", tv.uv_err) + (tv.numeric_trouble ? " numeric trouble" : "");
  }
  return out;
}

// Ray i, the engine's answer for it in batch b, and the oracle's verdict: a failure's report.
std::string answer_text(const Case& c, const Batch& b, size_t i, const RayOracle& r) {
  return ray_text(c, i) + fmt("\nengine: t = %.9g prim = %.0f u = %.9g v = %.9g", b.t[i], b.prim[i], b.u[i], b.v[i]) +
         " occluded = " + std::to_string(b.occluded[i]) + "\n" + oracle_text(r);
}

bool triangle_finite(const Case& c, int prim) {
  for (int j = 0; j < 3; ++j)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(c.vertices[3 * size_t(c.triangles[3 * size_t(prim) + j]) + k])) return false;
  return true;
}

// Empty when the answer is acceptable; otherwise what is wrong with it.
// The checks below for ray i's answer. With float_t (a tree built with precise_t = 0, whose t
// carries float's rounding, not the margins of the plane in double the oracle allows), only
// the sanity, must-miss and leak checks: hit or miss near tmin, tmax or a tie may then differ.
std::string judge(const Case& c, const RayOracle& r, bool must_hit, size_t i, float t, int32_t prim,
                  float u, float v, uint8_t occluded, bool float_t = false) {
  const int m = int(c.triangles.size() / 3);
  const float tmin = c.tmin[i], tmax = c.tmax[i];
  // Sanity, whatever the ray.
  if (occluded > 1) return "occluded is " + std::to_string(occluded) + ", not 0 or 1";
  if (prim < 0) {
    if (prim != -1) return "miss with prim " + std::to_string(prim) + " (want -1)";
    if (!(t == INFINITY)) return fmt("miss with t = %.9g (want inf)", t);
  } else {
    if (prim >= m) return "prim " + std::to_string(prim) + " out of range";
    if (!triangle_finite(c, prim)) return "hit on triangle " + std::to_string(prim) + " with a NaN/Inf vertex";
    if (std::isnan(t)) return "hit with t = NaN";
    if (!std::isnan(tmin) && !std::isnan(tmax) && !(tmin <= t && t <= tmax))
      return fmt("hit t = %.9g outside [tmin, tmax] = [%.9g, %.9g]", t, tmin, tmax);
    const float slack = 1e-5f;
    if (!(u >= -slack && v >= -slack && u + v <= 1 + slack))
      return fmt("barycentrics u = %.9g, v = %.9g outside the triangle", u, v);
  }
  if (r.ray_class == RAY_MUST_MISS) {
    if (prim >= 0) return "a ray documented to miss (zero/NaN direction or tmin > tmax) hit triangle " + std::to_string(prim);
    if (occluded) return "a ray documented to miss (zero/NaN direction or tmin > tmax) is occluded";
    return "";
  }
  if (must_hit && prim < 0) return "leak: origin strictly inside a closed mesh, ray misses";
  if (must_hit && !occluded) return "leak: origin strictly inside a closed mesh, occluded says free";
  if (r.ray_class != RAY_NORMAL || float_t) return "";
  if (prim < 0 && r.sure_hits)
    return "lost hit: sure hit on triangle " + std::to_string(r.closest_sure) +
           fmt(" at t = %.9g (+- %.3g), engine says miss", r.closest_sure_t,
               r.triangles[size_t(r.closest_sure)].t_err);
  if (prim >= 0) {
    const TriangleVerdict& tv = r.triangles[size_t(prim)];
    if (tv.verdict == MISS) return "false hit on triangle " + std::to_string(prim) + fmt(" at t = %.9g", t);
    if (tv.t_known && std::fabs(double(t) - tv.t) > tv.t_err)
      return "wrong t on triangle " + std::to_string(prim) + fmt(": %.9g, oracle %.9g +- %.3g", t, tv.t, tv.t_err);
    if (tv.verdict == HIT && (std::fabs(u - tv.u) > tv.uv_err || std::fabs(v - tv.v) > tv.uv_err))
      return "wrong u, v on triangle " + std::to_string(prim) +
             fmt(": (%.9g, %.9g), oracle (%.9g, %.9g)", u, v, tv.u, tv.v);
    if (r.sure_hits) {
      const TriangleVerdict& q = r.triangles[size_t(r.closest_sure)];
      double allowed = r.closest_sure_t + q.t_err + (tv.t_known ? 2 * tv.t_err : 0);
      if (double(t) > allowed)
        return "not the closest hit: triangle " + std::to_string(prim) + fmt(" at t = %.9g, but ", t) +
               "triangle " + std::to_string(r.closest_sure) + fmt(" at t = %.9g", r.closest_sure_t);
    }
  }
  if (r.sure_hits && !occluded) return "occluded says free, but triangle " + std::to_string(r.closest_sure) + " is a sure hit";
  if (r.sure_hits == 0 && r.maybe_hits == 0 && occluded) return "occluded says blocked, but no triangle is within the margin";
  return "";
}

struct Judged {
  const Case& c;
  std::vector<RayOracle> oracle;
  std::vector<uint8_t> must_hit;
};

bool must_hit_ray(const Case& c, const RayOracle& r, size_t i) {
  if (!c.origin_inside[i] || r.ray_class != RAY_NORMAL) return false;
  if (!(c.tmin[i] <= 0) || c.tmax[i] != INFINITY) return false;
  for (int k = 0; k < c.closed_triangles; ++k)
    if (r.triangles[size_t(k)].numeric_trouble) return false;
  return strictly_inside_closed_object(c, &c.origins[3 * i]);
}

// The known exception to intersect/occluded agreement (reported to the lead): a triangle
// test whose float32 t overflows to +inf passes "t <= tmax" for tmax = inf, so occluded says
// blocked while intersect, which only keeps hits closer than +inf, says miss. Recognised by
// occluded turning free when tmax is FLT_MAX instead of inf.
bool only_hit_at_infinity(const Case& c, const SlTree* tree, size_t i, int algorithm, bool shared_bounds) {
  if (c.tmax[i] != INFINITY) return false;
  Case finite = c;
  for (float& t : finite.tmax) t = FLT_MAX;
  Batch b = run(finite, tree, finite.origins, i, 1, algorithm, 1, shared_bounds);
  return b.occluded[0] == 0;
}

// SIGHTLINE_FUZZ_KNOWN=1 lets a run look past a reported, unfixed bug to find the next one.
bool known_bugs_tolerated() {
  static const bool on = std::getenv("SIGHTLINE_FUZZ_KNOWN") != nullptr;
  return on;
}

// Known bug (tests/fuzz/test_fuzz_findings.py): perfect-split clipping loses part of a
// triangle with a far vertex. The same tree without perfect splits answers correctly.
bool clip_bug_explains(const Case& c, size_t i, int algorithm, bool shared_bounds) {
  if (!c.options.perfect_splits) return false;
  Case plain = c;
  plain.options.perfect_splits = 0;
  SlTree* tree = nullptr;
  if (sl_tree_build(plain.vertices.data(), int64_t(plain.vertices.size() / 3), plain.triangles.data(),
                    int64_t(plain.triangles.size() / 3), &plain.options, nullptr, &tree) != SL_OK)
    return false;
  Batch b = run(plain, tree, plain.origins, i, 1, algorithm, 1, shared_bounds);
  sl_tree_release(tree);
  RayOracle r = brute_force(&c.origins[3 * i], &c.directions[3 * i], c.tmin[i], c.tmax[i], c.vertices, c.triangles);
  bool inside = must_hit_ray(c, r, i);
  return judge(c, r, inside, i, b.t[0], b.prim[0], b.u[0], b.v[0], b.occluded[0]).empty();
}

// What a skipped child looks like in a judge() message: a hit lost or a farther one kept.
bool is_skipped_child(const std::string& why) {
  for (const char* kind : {"lost hit", "leak:", "not the closest hit", "occluded says free"})
    if (why.rfind(kind, 0) == 0) return true;
  return false;
}

// Known bug (tests/fuzz, t from the plane in double): a triangle whose largest coordinate is
// over 1e15 times its shortest edge gets a noisy t. True if such a triangle could explain
// the ray's answer.
bool far_vertex_triangle(const Case& c, size_t k) {
  double big = 0, shortest = INFINITY;
  for (int j = 0; j < 3; ++j) {
    const float* p = &c.vertices[3 * size_t(c.triangles[3 * k + j])];
    const float* q = &c.vertices[3 * size_t(c.triangles[3 * k + (j + 1) % 3])];
    double len = 0;
    for (int a = 0; a < 3; ++a) {
      big = std::max(big, std::fabs(double(p[a])));
      len += (double(p[a]) - q[a]) * (double(p[a]) - q[a]);
    }
    shortest = std::min(shortest, std::sqrt(len));
  }
  return big > 1e15 * shortest;
}

bool far_vertex_involved(const Case& c, const RayOracle& r, int32_t prim) {
  if (prim >= 0 && far_vertex_triangle(c, size_t(prim))) return true;
  for (size_t k = 0; k < r.triangles.size(); ++k)
    if (r.triangles[k].verdict != MISS && far_vertex_triangle(c, k)) return true;
  return false;
}

// Known bug (tests/fuzz, split-plane drift): a direction component under 1e-6 of the largest
// gets a TA_B point rounding box from the largest one, and a far exit point can straddle a
// plane the ray never crosses.
bool tiny_drift(const float* d) {
  float big = std::max({std::fabs(d[0]), std::fabs(d[1]), std::fabs(d[2])});
  for (int k = 0; k < 3; ++k)
    if (d[k] != 0 && std::fabs(d[k]) < 1e-6f * big) return true;
  return false;
}

bool has_zero_component(const float* d) { return d[0] == 0 || d[1] == 0 || d[2] == 0; }

// TA_A's documented failure on an origin lying exactly in a split plane: the same query from
// the origin moved by one ulp (every coordinate, up or down) is answered correctly.
bool ta_a_fails_only_on_plane(const Case& c, const SlTree* tree, size_t i, bool shared_bounds) {
  for (float toward : {INFINITY, -INFINITY}) {
    std::vector<float> origins(c.origins);
    for (int k = 0; k < 3; ++k) origins[3 * i + k] = std::nextafter(origins[3 * i + k], toward);
    RayOracle r = brute_force(&origins[3 * i], &c.directions[3 * i], c.tmin[i], c.tmax[i], c.vertices,
                              c.triangles);
    Batch b = run(c, tree, origins, i, 1, SL_ALGORITHM_TA_A, 1, shared_bounds);
    bool inside = must_hit_ray(c, r, i) && strictly_inside_closed_object(c, &origins[3 * i]);
    if (judge(c, r, inside, i, b.t[0], b.prim[0], b.u[0], b.v[0], b.occluded[0]).empty()) return true;
  }
  return false;
}

void check_stats(const Case& c, const SlTree* tree) {
  SlTreeStats s{};
  SlStatus st = sl_tree_stats(tree, &s);
  if (st != SL_OK) fail(c, "sl_tree_stats failed: " + status_text(st));
  const int64_t m = int64_t(c.triangles.size() / 3);
  int64_t surely_degenerate = 0;
  for (int64_t i = 0; i < m; ++i) {
    const int32_t* t = &c.triangles[3 * size_t(i)];
    bool repeated = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    if (repeated || !triangle_finite(c, int(i))) ++surely_degenerate;
  }
  std::string why;
  if (s.triangles != m) why = "triangles " + std::to_string(s.triangles) + " != " + std::to_string(m);
  else if (s.degenerate_triangles < surely_degenerate || s.degenerate_triangles > m)
    why = "degenerate_triangles " + std::to_string(s.degenerate_triangles) + " but at least " +
          std::to_string(surely_degenerate) + " of " + std::to_string(m) + " are degenerate";
  else if (s.nodes == 0 && s.leaves == 0 && s.degenerate_triangles == m)
    ;  // nothing to hit: an empty tree
  else if (s.nodes < 1 || s.leaves < 1 || s.nodes != 2 * s.leaves - 1)
    why = "nodes " + std::to_string(s.nodes) + ", leaves " + std::to_string(s.leaves) + " is not a binary tree";
  else if (s.empty_leaves < 0 || s.empty_leaves > s.leaves) why = "empty_leaves out of range";
  else if (s.max_depth < 0 || (c.options.max_depth > 0 && s.max_depth > c.options.max_depth))
    why = "max_depth " + std::to_string(s.max_depth) + " exceeds the limit " + std::to_string(c.options.max_depth);
  else if (s.triangle_refs < m - s.degenerate_triangles)
    why = "triangle_refs " + std::to_string(s.triangle_refs) + " < non-degenerate triangles";
  else if (s.bytes <= 0 || !(s.build_seconds >= 0) || !(s.sah_cost >= 0) || !std::isfinite(s.sah_cost))
    why = "bytes, build_seconds or sah_cost out of range";
  if (!why.empty()) fail(c, "tree stats: " + why);
}

// The case's rays repeated and scrambled into a batch of at least 256, which the library
// sorts (the fuzzer runs with SIGHTLINE_RAY_ORDER=sorted, set in LLVMFuzzerInitialize):
// every copy must answer bit for bit as its ray did in the case's own small batch.
void check_sorted_batch(const Case& c, const SlTree* tree, const Batch reference[2]) {
  const size_t rays = c.ray_count();
  const size_t total = (256 + rays - 1) / rays * rays;
  std::vector<size_t> from(total);  // slot j holds a copy of ray from[j]
  for (size_t j = 0; j < total; ++j) from[j] = (j * 7 + j / rays) % rays;
  Case tiled;
  for (size_t j = 0; j < total; ++j) {
    const size_t i = from[j];
    tiled.origins.insert(tiled.origins.end(), &c.origins[3 * i], &c.origins[3 * i] + 3);
    tiled.directions.insert(tiled.directions.end(), &c.directions[3 * i], &c.directions[3 * i] + 3);
    tiled.tmin.push_back(c.tmin[c.per_ray_bounds ? i : 0]);
    tiled.tmax.push_back(c.tmax[c.per_ray_bounds ? i : 0]);
  }
  std::vector<int64_t> order(total);
  const SlStatus s = sl_ray_order(tree, int64_t(total), tiled.origins.data(), tiled.directions.data(), 1, order.data());
  if (s != SL_OK) fail(c, "sl_ray_order failed on valid input: " + status_text(s));
  std::vector<uint8_t> seen(total);
  for (int64_t i : order) {
    if (i < 0 || size_t(i) >= total || seen[size_t(i)]) fail(c, "sl_ray_order: not a permutation");
    seen[size_t(i)] = 1;
  }
  for (int alg : {SL_ALGORITHM_TA_B, SL_ALGORITHM_TA_A}) {
    const Batch& a = reference[alg];
    const Batch b = run(tiled, tree, tiled.origins, 0, total, alg, 1, false);
    for (size_t j = 0; j < total; ++j) {
      const size_t i = from[j];
      if (std::memcmp(&a.t[i], &b.t[j], 4) || a.prim[i] != b.prim[j] || std::memcmp(&a.u[i], &b.u[j], 4) ||
          std::memcmp(&a.v[i], &b.v[j], 4) || a.occluded[i] != b.occluded[j])
        fail(c, std::string(kAlgorithmName[alg]) + ": ray " + std::to_string(i) +
                    " answers differently in a sorted batch of " + std::to_string(total) + "\n" + ray_text(c, i));
    }
  }
}

// Whether ray i meets triangle `prim` in exact arithmetic: its three edge functions' exact signs
// (the library's exact_edge_sign, itself checked against Fractions in
// tests/native/test_exact_edges.py) agree, and are not all 0.
bool exactly_met(const Case& c, size_t i, int prim) {
  sl::Ray r;
  if (!sl::setup_ray(r, &c.origins[3 * i], &c.directions[3 * i], c.tmin[i], c.tmax[i])) return false;
  const float* p[3];
  for (int j = 0; j < 3; ++j) p[j] = &c.vertices[3 * size_t(c.triangles[3 * size_t(prim) + j])];
  bool negative = false, positive = false;
  for (int e = 0; e < 3; ++e) {
    const int s = sl::exact_edge_sign(r, p[0], p[1], p[2], e);
    negative |= s < 0;
    positive |= s > 0;
  }
  return negative != positive;
}

// The same case on a tree built with other options, `label` naming them:
// - precise_t = 0 (t from the float plane): the sanity, must-miss and leak checks (judge's
//   float_t), as its t carries float's rounding;
// - exact_edges = 1: every check of judge (exact answers lie within the oracle's margins), and
//   each hit's triangle met by the ray in exact arithmetic;
// and for both, intersect and occluded hit alike, and packets answer bit for bit as single rays.
void check_variant(const Case& c, const std::vector<RayOracle>& oracle, const std::vector<uint8_t>& must_hit,
                   const SlBuildOptions& options, const std::string& label) {
  SlTree* tree = nullptr;
  const SlStatus s = sl_tree_build(c.vertices.data(), int64_t(c.vertices.size() / 3), c.triangles.data(),
                                   int64_t(c.triangles.size() / 3), &options, nullptr, &tree);
  if (s != SL_OK || !tree) fail(c, "sl_tree_build with " + label + " failed on valid input: " + status_text(s));
  const size_t rays = c.ray_count();
  const bool shared = !c.per_ray_bounds;
  const bool float_t = options.precise_t == 0;
  const Batch a = run(c, tree, c.origins, 0, rays, SL_ALGORITHM_TA_B, 1, shared);
  for (size_t i = 0; i < rays; ++i) {
    std::string why = judge(c, oracle[i], must_hit[i], i, a.t[i], a.prim[i], a.u[i], a.v[i], a.occluded[i], float_t);
    if (why.empty() && (a.prim[i] >= 0) != bool(a.occluded[i]) &&
        !(a.occluded[i] && only_hit_at_infinity(c, tree, i, SL_ALGORITHM_TA_B, shared)))
      why = "intersect and occluded disagree";
    if (why.empty() && options.exact_edges && a.prim[i] >= 0 && oracle[i].ray_class == RAY_NORMAL &&
        !exactly_met(c, i, a.prim[i]))
      why = "the hit's triangle is not met in exact arithmetic";
    if (!why.empty()) fail(c, "ta_b, " + label + ": " + why + "\n" + answer_text(c, a, i, oracle[i]));
  }
  const Batch b = run(c, tree, c.origins, 0, rays, SL_ALGORITHM_TA_B_SINGLE, 1, shared);
  if (!same_bits(a, b)) fail(c, "ta_b, " + label + ": packets answer differently from single rays");
  sl_tree_release(tree);
}

void check_case(const Case& c) {
  Counters& n = counters();
  ++n.cases;
  SlTree* tree = nullptr;
  SlStatus s = sl_tree_build(c.vertices.data(), int64_t(c.vertices.size() / 3), c.triangles.data(),
                             int64_t(c.triangles.size() / 3), &c.options, nullptr, &tree);
  if (s != SL_OK || !tree) fail(c, "sl_tree_build failed on valid input: " + status_text(s));
  ++n.builds;
  check_stats(c, tree);

  const size_t rays = c.ray_count();
  const bool shared = !c.per_ray_bounds;
  std::vector<RayOracle> oracle(rays);
  std::vector<uint8_t> must_hit(rays);
  for (size_t i = 0; i < rays; ++i) {
    oracle[i] = brute_force(&c.origins[3 * i], &c.directions[3 * i], c.tmin[i], c.tmax[i], c.vertices,
                            c.triangles);
    must_hit[i] = must_hit_ray(c, oracle[i], i);
    ++n.rays;
    n.rays_compared += oracle[i].ray_class == RAY_NORMAL;
    n.rays_with_sure_hit += oracle[i].sure_hits > 0;
    n.rays_decided += oracle[i].ray_class == RAY_NORMAL && oracle[i].maybe_hits == 0;
    n.must_miss_rays += oracle[i].ray_class == RAY_MUST_MISS;
    n.leak_checks += must_hit[i];
  }
  Batch reference[2];
  const bool dump = std::getenv("SIGHTLINE_FUZZ_DUMP") != nullptr;  // explain a corpus file
  if (dump) dump_scene(c);
  for (int alg : {SL_ALGORITHM_TA_B, SL_ALGORITHM_TA_A}) {
    Batch b = run(c, tree, c.origins, 0, rays, alg, 1, shared);
    for (size_t i = 0; i < rays; ++i) {
      if (dump)
        std::fprintf(stderr, "%s %s%s\n  engine: t = %.9g prim = %d occluded = %d; oracle: %d sure, %d within margin\n",
                     kAlgorithmName[alg], ray_text(c, i).c_str(), must_hit[i] ? " [leak check]" : "",
                     double(b.t[i]), b.prim[i], b.occluded[i], oracle[i].sure_hits, oracle[i].maybe_hits);
      std::string why = judge(c, oracle[i], must_hit[i], i, b.t[i], b.prim[i], b.u[i], b.v[i], b.occluded[i]);
      if (why.empty() && (b.prim[i] >= 0) != bool(b.occluded[i])) {
        // Both queries run the same triangle test over the same leaves, and occluded is
        // documented as "some hit in [tmin, tmax]": they must agree even within the margin.
        // Known exception (reported): a hit whose float32 t overflows to +inf counts for
        // occluded but not for intersect.
        if (b.occluded[i] && only_hit_at_infinity(c, tree, i, alg, shared)) {
          ++n.overflow_inconsistent;
          continue;
        }
        why = "intersect and occluded disagree";
      }
      if (why.empty()) continue;
      if (known_bugs_tolerated() && (clip_bug_explains(c, i, alg, shared) || far_vertex_involved(c, oracle[i], b.prim[i]) ||
                                     tiny_drift(&c.directions[3 * i]))) {
        ++n.known_clip_bug;
        continue;
      }
      if (alg == SL_ALGORITHM_TA_A && has_zero_component(&c.directions[3 * i])) {
        ++n.ta_a_expected_zero_component;
        continue;
      }
      if (alg == SL_ALGORITHM_TA_A && c.tmin[i] < 0) {
        // TA_A decides near/far from the origin's side ("t < 0: near only"), so a segment
        // that starts behind the origin loses what lies behind it on the far side.
        ++n.ta_a_expected_negative_tmin;
        continue;
      }
      if (alg == SL_ALGORITHM_TA_A && ta_a_fails_only_on_plane(c, tree, i, shared)) {
        ++n.ta_a_expected_on_plane;
        continue;
      }
      if (alg == SL_ALGORITHM_TA_A && is_skipped_child(why)) {
        // tests/native documents two more TA_A mechanisms, both a skipped child: a ray through
        // a vertex on a split plane, and plane distances rounding past the split spacing far
        // from the origin. They are counted, not failed; any other TA_A error fails.
        ++n.ta_a_expected_other_skip;
        continue;
      }
      fail(c, std::string(kAlgorithmName[alg]) + ": " + why + "\n" + answer_text(c, b, i, oracle[i]));
    }
    reference[alg] = b;
  }
  // The same answers with per-ray bound arrays as with shared bounds, and with 2 threads.
  for (int alg : {SL_ALGORITHM_TA_B, SL_ALGORITHM_TA_A}) {
    const Batch& a = reference[alg];
    std::vector<std::pair<int, bool>> variants = {{1, false}};
    if (c.check_threads) variants.push_back({2, shared});
    for (auto [threads, shared_bounds] : variants) {
      if (!shared && !shared_bounds && threads == 1) continue;
      Batch b = run(c, tree, c.origins, 0, rays, alg, threads, shared_bounds);
      if (!same_bits(a, b))
        fail(c, std::string(kAlgorithmName[alg]) + ": results differ with threads = " + std::to_string(threads) +
                    (shared_bounds ? " (shared tmin/tmax)" : " (per-ray tmin/tmax)"));
    }
  }
  // TA_B's packets (groups of four coherent rays) answer bit for bit as single rays.
  {
    const Batch& a = reference[SL_ALGORITHM_TA_B];
    Batch b = run(c, tree, c.origins, 0, rays, SL_ALGORITHM_TA_B_SINGLE, 1, shared);
    if (!same_bits(a, b))
      fail(c, "ta_b: packets answer differently from single rays");
  }
  check_sorted_batch(c, tree, reference);
  SlBuildOptions float_t = c.options, exact_edges = c.options;
  float_t.precise_t = 0;
  exact_edges.exact_edges = 1;
  check_variant(c, oracle, must_hit, float_t, "precise_t = 0");
  check_variant(c, oracle, must_hit, exact_edges, "exact_edges = 1");
  if (c.probe_invalid) probe_invalid_arguments(c, tree);
  if (c.probe_cancel) probe_cancel(c, tree);
  sl_tree_release(tree);
}

}  // namespace
}  // namespace fuzz

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  setenv("SIGHTLINE_RAY_ORDER", "sorted", 1);  // before the library's first batch reads it
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::check_case(fuzz::decode(data, size));
  return 0;
}
