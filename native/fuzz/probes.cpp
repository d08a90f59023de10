// SPDX-License-Identifier: GPL-3.0-or-later
#include "probes.h"

#include <climits>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "oracle.h"
#include "report.h"

namespace fuzz {
namespace {

void expect_refused(const Case& c, SlStatus s, const char* call) {
  if (s == SL_OK) fail(c, std::string(call) + " accepted an invalid argument");
  if (s != SL_ERROR_INVALID_ARGUMENT)
    fail(c, std::string(call) + " returned status " + std::to_string(int(s)) + ", want SL_ERROR_INVALID_ARGUMENT");
  const char* e = sl_last_error();
  if (!e || !*e) fail(c, std::string(call) + " refused an argument without a message");
}

void probe_build(const Case& c) {
  const int64_t nv = int64_t(c.vertices.size() / 3);
  std::vector<int32_t> bad(c.triangles);
  bad.insert(bad.end(), {0, int32_t(nv - 1), int32_t(nv)});  // one index past the end
  SlTree* tree = nullptr;
  expect_refused(c, sl_tree_build(c.vertices.data(), nv, bad.data(), int64_t(bad.size() / 3), &c.options,
                                  nullptr, &tree), "sl_tree_build (index == vertex_count)");
  if (tree) fail(c, "sl_tree_build refused the input but returned a tree");
  bad.back() = -1;
  expect_refused(c, sl_tree_build(c.vertices.data(), nv, bad.data(), int64_t(bad.size() / 3), &c.options,
                                  nullptr, &tree), "sl_tree_build (negative index)");
  bad.back() = INT32_MAX;
  expect_refused(c, sl_tree_build(c.vertices.data(), nv, bad.data(), int64_t(bad.size() / 3), &c.options,
                                  nullptr, &tree), "sl_tree_build (index INT32_MAX)");
  const int64_t m = int64_t(c.triangles.size() / 3);
  expect_refused(c, sl_tree_build(c.vertices.data(), -1, c.triangles.data(), m, &c.options, nullptr, &tree),
                 "sl_tree_build (vertex_count -1)");
  expect_refused(c, sl_tree_build(c.vertices.data(), nv, c.triangles.data(), -1, &c.options, nullptr, &tree),
                 "sl_tree_build (triangle_count -1)");
  expect_refused(c, sl_tree_build(nullptr, nv, c.triangles.data(), m, &c.options, nullptr, &tree),
                 "sl_tree_build (vertices NULL)");
  if (m > 0)
    expect_refused(c, sl_tree_build(c.vertices.data(), nv, nullptr, m, &c.options, nullptr, &tree),
                   "sl_tree_build (triangles NULL)");
  expect_refused(c, sl_tree_build(c.vertices.data(), nv, c.triangles.data(), m, &c.options, nullptr, nullptr),
                 "sl_tree_build (out_tree NULL)");
  // An empty scene is valid.
  SlStatus s = sl_tree_build(c.vertices.data(), 0, c.triangles.data(), 0, &c.options, nullptr, &tree);
  if (s != SL_OK || !tree) fail(c, "sl_tree_build refused an empty scene with default options");
  sl_tree_release(tree);
  sl_tree_release(nullptr);
}

void probe_queries(const Case& c, const SlTree* tree) {
  const size_t count = c.ray_count();
  const int64_t n = int64_t(count);
  std::vector<float> t(count), u(count), v(count);
  std::vector<int32_t> prim(count);
  std::vector<uint8_t> occ(count);
  const float* o = c.origins.data();
  const float* d = c.directions.data();
  const float* lo = c.tmin.data();
  const float* hi = c.tmax.data();
  auto isect = [&](const SlTree* tr, int64_t count, const float* oo, int64_t los, int alg, int threads, float* tt) {
    return sl_intersect(tr, count, oo, d, lo, los, hi, 1, alg, threads, tt, prim.data(), u.data(), v.data(), nullptr);
  };
  expect_refused(c, isect(nullptr, n, o, 1, 0, 1, t.data()), "sl_intersect (tree NULL)");
  expect_refused(c, isect(tree, -1, o, 1, 0, 1, t.data()), "sl_intersect (ray_count -1)");
  expect_refused(c, isect(tree, n, nullptr, 1, 0, 1, t.data()), "sl_intersect (origins NULL)");
  expect_refused(c, isect(tree, n, o, 1, 0, 1, nullptr), "sl_intersect (out_t NULL)");
  expect_refused(c, isect(tree, n, o, 1, 3, 1, t.data()), "sl_intersect (algorithm 3)");
  expect_refused(c, isect(tree, n, o, 1, -1, 1, t.data()), "sl_intersect (algorithm -1)");
  expect_refused(c, isect(tree, n, o, 2, 0, 1, t.data()), "sl_intersect (tmin_stride 2)");
  expect_refused(c, isect(tree, n, o, -1, 0, 1, t.data()), "sl_intersect (tmin_stride -1)");
  expect_refused(c, isect(tree, n, o, 1, 0, -1, t.data()), "sl_intersect (threads -1)");
  expect_refused(c, sl_intersect(tree, n, o, d, lo, 1, hi, 1, 0, 1, t.data(), nullptr, nullptr, nullptr, nullptr),
                 "sl_intersect (out_prim NULL)");
  expect_refused(c, sl_occluded(nullptr, n, o, d, lo, 1, hi, 1, 0, 1, occ.data(), nullptr), "sl_occluded (tree NULL)");
  expect_refused(c, sl_occluded(tree, n, o, d, lo, 1, hi, 1, 0, 1, nullptr, nullptr), "sl_occluded (out NULL)");
  expect_refused(c, sl_occluded(tree, n, o, nullptr, lo, 1, hi, 1, 0, 1, occ.data(), nullptr),
                 "sl_occluded (directions NULL)");
  expect_refused(c, sl_occluded(tree, n, o, d, lo, 1, hi, 1, 5, 1, occ.data(), nullptr), "sl_occluded (algorithm 5)");
  // No rays is a valid, empty batch.
  if (isect(tree, 0, o, 1, 0, 1, t.data()) != SL_OK) fail(c, "sl_intersect refused an empty batch");
  if (sl_occluded(tree, 0, o, d, lo, 1, hi, 1, 0, 1, occ.data(), nullptr) != SL_OK)
    fail(c, "sl_occluded refused an empty batch");
  std::vector<int64_t> order(count);
  expect_refused(c, sl_ray_order(nullptr, n, o, d, 1, order.data()), "sl_ray_order (tree NULL)");
  expect_refused(c, sl_ray_order(tree, -1, o, d, 1, order.data()), "sl_ray_order (ray_count -1)");
  expect_refused(c, sl_ray_order(tree, n, nullptr, d, 1, order.data()), "sl_ray_order (origins NULL)");
  expect_refused(c, sl_ray_order(tree, n, o, d, 1, nullptr), "sl_ray_order (out_order NULL)");
  expect_refused(c, sl_ray_order(tree, n, o, d, -1, order.data()), "sl_ray_order (threads -1)");
  if (sl_ray_order(tree, 0, o, d, 1, order.data()) != SL_OK) fail(c, "sl_ray_order refused an empty batch");
  SlTreeStats s;
  expect_refused(c, sl_tree_stats(nullptr, &s), "sl_tree_stats (tree NULL)");
  expect_refused(c, sl_tree_stats(tree, nullptr), "sl_tree_stats (out NULL)");
}

// Unusual options: the build either refuses them with a message or gives a correct tree.
constexpr int kWeirdOptions = 20;
void probe_options(const Case& c) {
  SlBuildOptions o = c.options;
  const float nan = NAN;
  switch (c.weird_option % kWeirdOptions) {
    case 0: o.traversal_cost = 0; break;
    case 1: o.traversal_cost = -1; break;
    case 2: o.traversal_cost = nan; break;
    case 3: o.intersection_cost = 0; break;
    case 4: o.intersection_cost = -1; break;
    case 5: o.intersection_cost = INFINITY; break;
    case 6: o.empty_bonus = 1; break;
    case 7: o.empty_bonus = -0.5f; break;
    case 8: o.empty_bonus = nan; break;
    case 9: o.max_leaf_size = 0; break;
    case 10: o.max_leaf_size = -1; break;
    case 11: o.max_leaf_size = INT32_MAX; break;
    case 12: o.max_depth = -1; break;
    case 13: o.max_depth = INT32_MAX; o.traversal_cost = 0; break;
    case 14: o.perfect_splits = 2; break;
    case 15: (c.weird_option & 1 ? o.exact_edges : o.precise_t) = 2; break;
    case 16: o.leaf_cost = c.weird_option & 1 ? -1.0f : nan; break;
    case 17: o.duplicate_cost = c.weird_option & 1 ? -1.0f : nan; break;
    case 18: o.duplicate_cost = 1e30f; break;  // accepted: a split that duplicates is never taken
    default: o.threads = -1; break;
  }
  SlTree* tree = nullptr;
  SlStatus s = sl_tree_build(c.vertices.data(), int64_t(c.vertices.size() / 3), c.triangles.data(),
                             int64_t(c.triangles.size() / 3), &o, nullptr, &tree);
  if (s == SL_ERROR_INVALID_ARGUMENT) {
    const char* e = sl_last_error();
    if (!e || !*e) fail(c, "sl_tree_build refused unusual options without a message");
    if (tree) fail(c, "sl_tree_build refused unusual options but returned a tree");
    ++counters().options_rejected;
    return;
  }
  if (s != SL_OK || !tree)
    fail(c, "sl_tree_build with unusual option " + std::to_string(c.weird_option % kWeirdOptions) + " returned status " +
                std::to_string(int(s)));
  // Accepted: TA_B on this tree must still agree with the oracle on rays with sure answers.
  const size_t n = c.ray_count();
  std::vector<float> t(n), u(n), v(n);
  std::vector<int32_t> prim(n);
  if (sl_intersect(tree, int64_t(n), c.origins.data(), c.directions.data(), c.tmin.data(), 1, c.tmax.data(), 1,
                   SL_ALGORITHM_TA_B, 1, t.data(), prim.data(), u.data(), v.data(), nullptr) != SL_OK)
    fail(c, "sl_intersect failed on a tree built with unusual options");
  for (size_t i = 0; i < n; ++i) {
    RayOracle r = brute_force(&c.origins[3 * i], &c.directions[3 * i], c.tmin[i], c.tmax[i], c.vertices, c.triangles);
    bool wrong = (r.sure_hits && prim[i] < 0) ||
                 (prim[i] >= 0 && r.triangles[size_t(prim[i])].verdict == MISS) ||
                 (r.ray_class == RAY_MUST_MISS && prim[i] >= 0);
    if (wrong)
      fail(c, "TA_B wrong on a tree built with unusual option " + std::to_string(c.weird_option % kWeirdOptions) + ": " +
                  ray_text(c, i) + " prim " + std::to_string(prim[i]));
  }
  sl_tree_release(tree);
}

}  // namespace

void probe_invalid_arguments(const Case& c, const SlTree* tree) {
  probe_build(c);
  probe_queries(c, tree);
  probe_options(c);
}

void probe_cancel(const Case& c, const SlTree* tree) {
  const size_t n = c.ray_count();
  std::vector<float> t(n), u(n), v(n), t2(n), u2(n), v2(n);
  std::vector<int32_t> prim(n), prim2(n);
  SlProgress p{};
  p.cancel = 1;
  SlStatus s = sl_intersect(tree, int64_t(n), c.origins.data(), c.directions.data(), c.tmin.data(), 1,
                            c.tmax.data(), 1, SL_ALGORITHM_TA_B, 1, t.data(), prim.data(), u.data(), v.data(), &p);
  if (s == SL_ERROR_CANCELLED) {
    const char* e = sl_last_error();
    if (!e || !*e) fail(c, "sl_intersect cancelled without a message");
    ++counters().cancel_honoured;
  } else if (s == SL_OK) {
    // Finished before looking at the flag: then the answers must be the normal ones.
    if (sl_intersect(tree, int64_t(n), c.origins.data(), c.directions.data(), c.tmin.data(), 1, c.tmax.data(), 1,
                     SL_ALGORITHM_TA_B, 1, t2.data(), prim2.data(), u2.data(), v2.data(), nullptr) != SL_OK ||
        std::memcmp(t.data(), t2.data(), 4 * n) || prim != prim2)
      fail(c, "sl_intersect with a preset cancel flag returned SL_OK with different answers");
  } else {
    fail(c, "sl_intersect with a preset cancel flag returned status " + std::to_string(int(s)));
  }
  std::vector<uint8_t> occ(n);
  p = SlProgress{};
  p.cancel = 1;
  s = sl_occluded(tree, int64_t(n), c.origins.data(), c.directions.data(), c.tmin.data(), 1, c.tmax.data(), 1,
                  SL_ALGORITHM_TA_A, 1, occ.data(), &p);
  if (s != SL_OK && s != SL_ERROR_CANCELLED)
    fail(c, "sl_occluded with a preset cancel flag returned status " + std::to_string(int(s)));
  p = SlProgress{};
  p.cancel = 1;
  SlTree* built = nullptr;
  s = sl_tree_build(c.vertices.data(), int64_t(c.vertices.size() / 3), c.triangles.data(),
                    int64_t(c.triangles.size() / 3), &c.options, &p, &built);
  if (s == SL_ERROR_CANCELLED) {
    if (built) fail(c, "sl_tree_build cancelled but returned a tree");
  } else if (s != SL_OK || !built) {
    fail(c, "sl_tree_build with a preset cancel flag returned status " + std::to_string(int(s)));
  }
  sl_tree_release(built);
}

}  // namespace fuzz
