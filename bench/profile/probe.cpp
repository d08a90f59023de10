// SPDX-License-Identifier: GPL-3.0-or-later
// Profiling probe: builds sightline's tree from the native sources (not the shared library)
// and traverses the benchmark's rays with counting queries, so that leaf visits and triangle
// tests per ray can be compared between TA_B and TA_A and against the SAH estimate. Also the
// target for callgrind (build with -g). Reads the same DIR as the Embree harness.
//
//   probe DIR intersect|occluded ta_b|ta_a|ta_a_div|coherence RUNS [Ci] [leaf] [perfect]
// ta_a_div: TA_A dividing at every node, as in the 1997 papers; coherence: leaf sharing in ray
// groups. (Packets are the library's own now: the bench's ta_b against ta_b_single. The
// fast_tab.h prototype's modes ta_b_fast, ta_b_ref and plane_t are in git at 7b816aa.)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>
#include <time.h>

#include "../embree_harness/rayio.h"
#include "kdtree.h"
#include "traverse.h"

using namespace sl;

// Thread-CPU seconds: the machine is shared, wall time is not what the code spent.
static double now() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// What both counting queries count, and their leaf loop: `test(id)` tests one triangle and
// says whether the query may stop.
struct LeafCounts {
  uint64_t leaves = 0, tests = 0, empty = 0;
  // TA_B's inner-node steps (traverse.h tells a query that has step()): on one side of the
  // plane, crossing it (a point pushed), or lying in it; and how many came before the first leaf.
  uint64_t one_side = 0, crossings = 0, in_plane = 0, first_descent = 0;
  void step(TabStep what) {
    ++(what == TabStep::kOneSide ? one_side : what == TabStep::kCrossing ? crossings : in_plane);
    first_descent += leaves == 0;
  }
  template <class Test>
  bool each_triangle(const Tree& tree, const KdNode& node, Test test) {
    LeafList list = tree.leaf_list(node);
    ++leaves;
    if (!list.count) ++empty;
    for (uint32_t i = 0; i < list.count; ++i) {
      ++tests;
      if (test(int32_t(list.ids[i]))) return true;
    }
    return false;
  }
};

// The same leaf rules as traverse.h's ClosestHit / AnyHit, with counters.
struct CountClosest : LeafCounts {
  float t = kInf;
  int32_t prim = -1;
  float limit;
  uint64_t repeats = 0;
  int32_t seen[64];
  int nseen = 0;
  void note(int32_t id) {
    for (int i = 0; i < nseen; ++i)
      if (seen[i] == id) { ++repeats; return; }
    if (nseen < 64) seen[nseen++] = id;
  }
  explicit CountClosest(float tmax) : limit(tmax) {}
  bool leaf(const Tree& tree, const Ray& r, const KdNode& node, float t_exit) {
    each_triangle(tree, node, [&](int32_t id) {
      TriangleHit h;
      note(id);
      if (intersect_triangle(r, tree.vertex(id, 0), tree.vertex(id, 1), tree.vertex(id, 2), r.tmin, limit, h)) {
        if (h.t < t || (h.t == t && id < prim)) { t = h.t; prim = id; limit = h.t; }
      }
      return false;
    });
    return prim >= 0 && t <= t_exit;
  }
  bool done() const { return false; }
};

struct CountAny : LeafCounts {
  bool hit = false;
  bool leaf(const Tree& tree, const Ray& r, const KdNode& node, float) {
    auto test = [&](int32_t id) {
      TriangleHit h;
      return intersect_triangle(r, tree.vertex(id, 0), tree.vertex(id, 1), tree.vertex(id, 2), r.tmin, r.tmax, h);
    };
    if (each_triangle(tree, node, test)) hit = true;
    return hit;
  }
  bool done() const { return hit; }
};

struct Counts {
  uint64_t leaves = 0, tests = 0, empty = 0, hits = 0, repeats = 0;
  uint64_t one_side = 0, crossings = 0, in_plane = 0, first_descent = 0;
  void add_steps(const LeafCounts& q) {
    one_side += q.one_side, crossings += q.crossings, in_plane += q.in_plane, first_descent += q.first_descent;
  }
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
      if (setup_ray(r, &O[3 * i], &D[3 * i], tmin[i], tmax[i])) {
        if (algorithm == 2) traverse_ta_a<true>(tree, r, q);
        else traverse(tree, r, q, algorithm);
      }
      c.leaves += q.leaves; c.tests += q.tests; c.empty += q.empty; c.hits += q.prim >= 0; c.repeats += q.repeats;
      c.add_steps(q);
    } else {
      CountAny q;
      if (setup_ray(r, &O[3 * i], &D[3 * i], tmin[i], tmax[i])) {
        if (algorithm == 2) traverse_ta_a<true>(tree, r, q);
        else traverse(tree, r, q, algorithm);
      }
      c.leaves += q.leaves; c.tests += q.tests; c.empty += q.empty; c.hits += q.hit;
      c.add_steps(q);
    }
  }
  return c;
}

// Leaf visits of one ray, for the packet-coherence estimate.
struct RecordClosest : CountClosest {
  std::vector<const KdNode*>* seen;
  RecordClosest(float tmax, std::vector<const KdNode*>* s) : CountClosest(tmax), seen(s) {}
  bool leaf(const Tree& tree, const Ray& r, const KdNode& node, float t_exit) {
    seen->push_back(&node);
    return CountClosest::leaf(tree, r, node, t_exit);
  }
};

// How much work a packet of g consecutive rays would share: the leaves the packet must visit
// (the union of its rays' leaves) against the sum of the rays' own leaf visits. A ratio near g
// means a packet does one ray's walk for g rays; near 1 means no sharing.
static void coherence(const Tree& tree, const std::vector<float>& O, const std::vector<float>& D,
                      const std::vector<float>& tmin, const std::vector<float>& tmax) {
  size_t n = O.size() / 3;
  std::vector<std::vector<const KdNode*>> paths(n);
  for (size_t i = 0; i < n; ++i) {
    Ray r;
    RecordClosest q(tmax[i], &paths[i]);
    if (setup_ray(r, &O[3 * i], &D[3 * i], tmin[i], tmax[i])) traverse(tree, r, q, SL_ALGORITHM_TA_B);
  }
  std::printf("{");
  for (size_t g : {2, 4, 8, 16}) {
    double own = 0, uni = 0;
    for (size_t b = 0; b + g <= n; b += g) {
      std::vector<const KdNode*> u;
      for (size_t i = b; i < b + g; ++i) {
        own += paths[i].size();
        u.insert(u.end(), paths[i].begin(), paths[i].end());
      }
      std::sort(u.begin(), u.end());
      uni += std::unique(u.begin(), u.end()) - u.begin();
    }
    std::printf("%s\"sharing_%zu\": %.2f", g == 2 ? "" : ", ", g, own / std::max(1.0, uni));
  }
  std::printf("}\n");
}

int main(int argc, char** argv) {
  const std::string alg = argc > 3 ? argv[3] : "";
  // an unknown mode (such as a removed one) would otherwise run as ta_b under its own name
  if (argc < 5 || (alg != "ta_b" && alg != "ta_a" && alg != "ta_a_div" && alg != "coherence")) {
    std::fprintf(stderr, "usage: %s DIR intersect|occluded ta_b|ta_a|ta_a_div|coherence RUNS [Ci] [leaf] [perfect]\n",
                 argv[0]);
    return 2;
  }
  std::string dir = argv[1], query = argv[2];
  int runs = std::atoi(argv[4]);
  Tree tree;
  sl_build_options_default(&tree.options);
  if (argc > 5) tree.options.intersection_cost = std::atof(argv[5]);
  if (argc > 6) tree.options.max_leaf_size = std::atoi(argv[6]);
  if (argc > 7) tree.options.perfect_splits = std::atoi(argv[7]);
  tree.options.threads = 1;
  const RayFolder folder = read_ray_folder(dir);
  const auto &V = folder.V, &O = folder.O, &D = folder.D, &tmin = folder.tmin, &tmax = folder.tmax;
  const auto& T = folder.T;
  // the tree's own copy of the geometry, as sl_tree_build makes it
  set_geometry(tree, V.data(), int64_t(V.size() / 3), T.data(), int64_t(T.size() / 3));
  auto b0 = std::chrono::steady_clock::now();
  build_tree(tree, nullptr);
  double build = std::chrono::duration<double>(std::chrono::steady_clock::now() - b0).count();
  size_t n = O.size() / 3;
  int algorithm = alg == "ta_a" ? SL_ALGORITHM_TA_A : alg == "ta_a_div" ? 2 : SL_ALGORITHM_TA_B;
  if (alg == "coherence") {
    coherence(tree, O, D, tmin, tmax);
    return 0;
  }
  Counts c;
  std::vector<double> times;
  for (int run = 0; run <= runs; ++run) {
    double q0 = now();
    c = run_rays(tree, query, algorithm, O, D, tmin, tmax);
    double s = now() - q0;
    if (run > 0 || runs == 0) times.push_back(s);
  }
  std::sort(times.begin(), times.end());
  double med = times[times.size() / 2];
  const SlTreeStats& st = tree.stats;
  const double per_ray = 1.0 / double(std::max<size_t>(1, n));
  // Inner-node steps (TA_B only: TA_A's walk does not report them): all of them, those on one
  // side of the plane, those that push a crossing point, and those before the first leaf.
  const uint64_t steps = c.one_side + c.crossings + c.in_plane;
  std::printf("{\"alg\": \"%s\", \"rays\": %zu, \"hits\": %llu, \"mrays\": %.3f, \"leaves_per_ray\": %.2f, "
              "\"empty_leaves_per_ray\": %.2f, \"tests_per_ray\": %.2f, \"repeated_tests_per_ray\": %.2f, "
              "\"steps_per_ray\": %.2f, \"one_side_steps_per_ray\": %.2f, \"crossings_per_ray\": %.2f, "
              "\"first_descent_steps_per_ray\": %.2f, \"build_s\": %.3f, \"nodes\": %lld, "
              "\"leaves\": %lld, \"empty\": %lld, \"depth\": %lld, \"refs_per_tri\": %.2f, \"sah\": %.2f}\n",
              alg.c_str(), n, (unsigned long long)c.hits, n / med / 1e6, double(c.leaves) * per_ray,
              double(c.empty) * per_ray, double(c.tests) * per_ray, double(c.repeats) * per_ray, double(steps) * per_ray,
              double(c.one_side) * per_ray, double(c.crossings) * per_ray, double(c.first_descent) * per_ray, build,
              (long long)st.nodes, (long long)st.leaves, (long long)st.empty_leaves, (long long)st.max_depth,
              double(st.triangle_refs) / std::max<int64_t>(1, st.triangles), st.sah_cost);
  return 0;
}
