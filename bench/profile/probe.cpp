// SPDX-License-Identifier: GPL-3.0-or-later
// Profiling probe: builds sightline's tree from the native sources (not the shared library)
// and traverses the benchmark's rays with counting queries, so that leaf visits and triangle
// tests per ray can be compared between TA_B and TA_A and against the SAH estimate. Also the
// target for callgrind (build with -g). Reads the same DIR as the Embree harness.
//
//   probe DIR intersect|occluded ta_b|ta_a RUNS [Ci] [leaf] [perfect]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "../embree_harness/rayio.h"
#include "kdtree.h"
#include "traverse.h"

using namespace sl;

// The same leaf rules as traverse.h's ClosestHit / AnyHit, with counters.
struct CountClosest {
  float t = kInf;
  int32_t prim = -1;
  float limit;
  uint64_t leaves = 0, tests = 0, empty = 0;
  explicit CountClosest(float tmax) : limit(tmax) {}
  bool leaf(const Tree& tree, const Ray& r, const KdNode& node, float t_exit) {
    LeafList list = tree.leaf_list(node);
    ++leaves;
    if (!list.count) ++empty;
    for (uint32_t i = 0; i < list.count; ++i) {
      const int32_t id = int32_t(list.ids[i]);
      TriangleHit h;
      ++tests;
      if (intersect_triangle(r, tree.vertex(id, 0), tree.vertex(id, 1), tree.vertex(id, 2), r.tmin, limit, h)) {
        if (h.t < t || (h.t == t && id < prim)) { t = h.t; prim = id; limit = h.t; }
      }
    }
    return prim >= 0 && t <= t_exit;
  }
  bool done() const { return false; }
};

struct CountAny {
  bool hit = false;
  uint64_t leaves = 0, tests = 0, empty = 0;
  bool leaf(const Tree& tree, const Ray& r, const KdNode& node, float) {
    LeafList list = tree.leaf_list(node);
    ++leaves;
    if (!list.count) ++empty;
    for (uint32_t i = 0; i < list.count; ++i) {
      const int32_t id = int32_t(list.ids[i]);
      TriangleHit h;
      ++tests;
      if (intersect_triangle(r, tree.vertex(id, 0), tree.vertex(id, 1), tree.vertex(id, 2), r.tmin, r.tmax, h)) {
        hit = true;
        return true;
      }
    }
    return false;
  }
  bool done() const { return hit; }
};

struct Counts {
  uint64_t leaves = 0, tests = 0, empty = 0, hits = 0;
};

// Not inlined, so that callgrind can collect the traversal alone (--toggle-collect=run_rays*).
__attribute__((noinline)) Counts run_rays(const Tree& tree, const std::string& query, int algorithm,
                                          const std::vector<float>& O, const std::vector<float>& D,
                                          const std::vector<float>& tmin, const std::vector<float>& tmax) {
  Counts c;
  size_t n = O.size() / 3;
  for (size_t i = 0; i < n; ++i) {
    Ray r;
    if (query == "intersect") {
      CountClosest q(tmax[i]);
      if (setup_ray(r, &O[3 * i], &D[3 * i], tmin[i], tmax[i])) traverse(tree, r, q, algorithm);
      c.leaves += q.leaves; c.tests += q.tests; c.empty += q.empty; c.hits += q.prim >= 0;
    } else {
      CountAny q;
      if (setup_ray(r, &O[3 * i], &D[3 * i], tmin[i], tmax[i])) traverse(tree, r, q, algorithm);
      c.leaves += q.leaves; c.tests += q.tests; c.empty += q.empty; c.hits += q.hit;
    }
  }
  return c;
}

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s DIR intersect|occluded ta_b|ta_a RUNS [Ci] [leaf] [perfect]\n", argv[0]);
    return 2;
  }
  std::string dir = argv[1], query = argv[2], alg = argv[3];
  int runs = std::atoi(argv[4]);
  Tree tree;
  sl_build_options_default(&tree.options);
  if (argc > 5) tree.options.intersection_cost = std::atof(argv[5]);
  if (argc > 6) tree.options.max_leaf_size = std::atoi(argv[6]);
  if (argc > 7) tree.options.perfect_splits = std::atoi(argv[7]);
  tree.options.threads = 1;
  auto V = read_array<float>(dir + "/V.f32");
  auto T = read_array<int>(dir + "/T.i32");
  auto O = read_array<float>(dir + "/O.f32");
  auto D = read_array<float>(dir + "/D.f32");
  auto tmin = read_array<float>(dir + "/tmin.f32");
  auto tmax = read_array<float>(dir + "/tmax.f32");
  tree.vertices = V;
  tree.triangles.assign(T.begin(), T.end());
  auto b0 = std::chrono::steady_clock::now();
  build_tree(tree, nullptr);
  double build = std::chrono::duration<double>(std::chrono::steady_clock::now() - b0).count();
  size_t n = O.size() / 3;
  int algorithm = alg == "ta_a" ? SL_ALGORITHM_TA_A : SL_ALGORITHM_TA_B;
  uint64_t leaves = 0, tests = 0, empty = 0, hits = 0;
  std::vector<double> times;
  for (int run = 0; run <= runs; ++run) {
    auto q0 = std::chrono::steady_clock::now();
    Counts c = run_rays(tree, query, algorithm, O, D, tmin, tmax);
    leaves = c.leaves; tests = c.tests; empty = c.empty; hits = c.hits;
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - q0).count();
    if (run > 0 || runs == 0) times.push_back(s);
  }
  std::sort(times.begin(), times.end());
  double med = times[times.size() / 2];
  const SlTreeStats& st = tree.stats;
  std::printf("{\"alg\": \"%s\", \"rays\": %zu, \"hits\": %llu, \"mrays\": %.3f, \"leaves_per_ray\": %.2f, "
              "\"empty_leaves_per_ray\": %.2f, \"tests_per_ray\": %.2f, \"build_s\": %.3f, \"nodes\": %lld, "
              "\"leaves\": %lld, \"empty\": %lld, \"depth\": %lld, \"refs_per_tri\": %.2f, \"sah\": %.2f}\n",
              alg.c_str(), n, (unsigned long long)hits, n / med / 1e6, double(leaves) / n, double(empty) / n,
              double(tests) / n, build, (long long)st.nodes, (long long)st.leaves, (long long)st.empty_leaves,
              (long long)st.max_depth, double(st.triangle_refs) / std::max<int64_t>(1, st.triangles), st.sah_cost);
  return 0;
}
