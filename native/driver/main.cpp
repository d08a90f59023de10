// SPDX-License-Identifier: GPL-3.0-or-later
// sl_driver: runs the hard-case and the seeded random corpus through the C ABI and writes every
// result to a file; built for linux-x64 and windows-x64 from this one source, so that the two
// files can be compared bit for bit (`make test-windows`).
//
//   sl_driver run LIBRARY OUT [--seed N] [--scale N] [--hard-only]
//                                     exit 0 ok, 1 usage/load, 3 self-check failed
//   sl_driver compare A B                              exit 0 bit-identical, 2 different
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "corpus.h"
#include "loader.h"
#include "results.h"

namespace {

const uint64_t kDefaultSeed = 0x5167687469ull;
// Output slots are pre-filled so that a slot the library leaves alone is still deterministic.
const uint32_t kSentinelBits = 0x7fc0dead;

struct Run {
  SlApi api;
  ResultWriter out;
  int self_check_failures = 0;
};

float sentinel() {
  float f;
  std::memcpy(&f, &kSentinelBits, 4);
  return f;
}

std::string last_error(const SlApi& api) {
  const char* message = api.last_error();
  return message ? message : "(null)";
}

struct Hits {
  int32_t status = -1;
  std::vector<float> t, u, v;
  std::vector<int32_t> prim;
  int32_t occluded_status = -1;
  std::vector<uint8_t> occluded;
  bool operator==(const Hits& o) const {
    auto same = [](const std::vector<float>& a, const std::vector<float>& b) {
      return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * 4) == 0);
    };
    return status == o.status && occluded_status == o.occluded_status && same(t, o.t) && same(u, o.u) &&
           same(v, o.v) && prim == o.prim && occluded == o.occluded;
  }
};

Hits query(const SlApi& api, const SlTree* tree, const Case& c, int32_t algorithm, int32_t threads) {
  const int64_t n = c.rays.count();
  const size_t un = size_t(n);
  Hits h;
  h.t.assign(un, sentinel());
  h.u.assign(un, sentinel());
  h.v.assign(un, sentinel());
  h.prim.assign(un, -7);
  h.occluded.assign(un, 0xab);
  const int64_t stride = c.shared_t ? 0 : 1;
  const Rays& r = c.rays;
  h.status = api.intersect(tree, n, r.origins.data(), r.directions.data(), r.tmin.data(), stride, r.tmax.data(),
                           stride, algorithm, threads, h.t.data(), h.prim.data(), h.u.data(), h.v.data(), nullptr);
  h.occluded_status = api.occluded(tree, n, r.origins.data(), r.directions.data(), r.tmin.data(), stride,
                                   r.tmax.data(), stride, algorithm, threads, h.occluded.data(), nullptr);
  return h;
}

SlBuildOptions build_options(const SlApi& api, const Case& c, int32_t threads) {
  SlBuildOptions options;
  api.build_options_default(&options);
  options.threads = threads;
  if (c.tweak_build) {
    options.traversal_cost = 15;
    options.intersection_cost = 20;
    options.perfect_splits = 0;
  }
  return options;
}

// Everything in the stats but build_seconds, which is a clock reading.
void stats_arrays(const SlTreeStats& s, std::vector<int64_t>& ints, std::vector<double>& reals,
                  std::vector<float>& bounds) {
  ints = {s.triangles, s.degenerate_triangles, s.nodes, s.leaves, s.empty_leaves, s.max_depth, s.triangle_refs, s.bytes};
  reals = {s.sah_cost};
  bounds = {s.bounds_min[0], s.bounds_min[1], s.bounds_min[2], s.bounds_max[0], s.bounds_max[1], s.bounds_max[2]};
}

bool build(Run& run, const Case& c, int32_t threads, SlTree** tree, int32_t& status) {
  const SlBuildOptions options = build_options(run.api, c, threads);
  *tree = nullptr;
  status = run.api.tree_build(c.scene.vertices.data(), c.scene.vertex_count(), c.scene.triangles.data(),
                              c.scene.triangle_count(), &options, nullptr, tree);
  return status == SL_OK;
}

void run_case(Run& run, const Case& c) {
  const std::string& name = c.name;
  const SlApi& api = run.api;
  const int64_t digest = int64_t(input_digest(c));
  run.out.add(name + "/input_digest", &digest, 1);

  SlTree* tree = nullptr;
  int32_t status = -1;
  const bool built = build(run, c, 1, &tree, status);
  run.out.add(name + "/build_status", &status, 1);
  if (!built) {
    run.out.add_text(name + "/build_error", last_error(api));
    std::printf("%-48s build failed (status %d): %s\n", name.c_str(), status, last_error(api).c_str());
    return;
  }
  SlTreeStats stats{};
  const int32_t stats_status = api.tree_stats(tree, &stats);
  run.out.add(name + "/stats_status", &stats_status, 1);
  std::vector<int64_t> ints;
  std::vector<double> reals;
  std::vector<float> bounds;
  stats_arrays(stats, ints, reals, bounds);
  run.out.add(name + "/stats_counts", ints.data(), ints.size());
  run.out.add(name + "/stats_sah_cost", reals.data(), reals.size());
  run.out.add(name + "/stats_bounds", bounds.data(), bounds.size());

  // A second build on two threads should give the same tree (a warning, not a failure:
  // the header promises thread-independence for queries only).
  SlTree* tree2 = nullptr;
  int32_t status2 = -1;
  if (build(run, c, 2, &tree2, status2)) {
    SlTreeStats stats2{};
    api.tree_stats(tree2, &stats2);
    std::vector<int64_t> ints2;
    std::vector<double> reals2;
    std::vector<float> bounds2;
    stats_arrays(stats2, ints2, reals2, bounds2);
    if (ints2 != ints || std::memcmp(reals2.data(), reals.data(), 8) != 0)
      std::printf("warning: %s: the tree built on 2 threads differs from the 1-thread tree\n", name.c_str());
    api.tree_release(tree2);
  }

  const int64_t n = c.rays.count();
  const char* algorithm_names[2] = {"ta_b", "ta_a"};
  std::string summary;
  for (int32_t algorithm : {SL_ALGORITHM_TA_B, SL_ALGORITHM_TA_A}) {
    const std::string prefix = name + "/" + algorithm_names[algorithm] + "/";
    const Hits h = query(api, tree, c, algorithm, 1);
    run.out.add(prefix + "intersect_status", &h.status, 1);
    run.out.add(prefix + "t", h.t.data(), h.t.size());
    run.out.add(prefix + "prim", h.prim.data(), h.prim.size());
    run.out.add(prefix + "u", h.u.data(), h.u.size());
    run.out.add(prefix + "v", h.v.data(), h.v.size());
    run.out.add(prefix + "occluded_status", &h.occluded_status, 1);
    run.out.add(prefix + "occluded", h.occluded.data(), h.occluded.size());
    // The header promises results independent of the thread count: check it on 2, 3 and all
    // cores (3 on a 2-core machine: more threads than cores, so the threads' shared sort waits
    // at its barrier for a thread that is not running).
    for (int32_t threads : {2, 3, 0}) {
      if (!(query(api, tree, c, algorithm, threads) == h)) {
        std::printf("FAIL: %s %s: results with threads=%d differ from threads=1\n", name.c_str(),
                    algorithm_names[algorithm], threads);
        ++run.self_check_failures;
      }
    }
    int64_t hits = 0, blocked = 0, leaks = 0;
    for (int64_t i = 0; i < n; ++i) {
      hits += h.prim[size_t(i)] >= 0;
      blocked += h.occluded[size_t(i)] != 0;
      if (i < c.inside_rays) leaks += h.prim[size_t(i)] < 0;
    }
    char line[160];
    std::snprintf(line, sizeof line, "  %s: %" PRId64 " hits %" PRId64 " occluded", algorithm_names[algorithm], hits, blocked);
    summary += line;
    if (c.inside_rays) {
      std::snprintf(line, sizeof line, " %" PRId64 " leaks", leaks);
      summary += line;
    }
    if (h.status != SL_OK || h.occluded_status != SL_OK) {
      std::snprintf(line, sizeof line, " (status %d/%d: %s)", h.status, h.occluded_status, last_error(api).c_str());
      summary += line;
    }
  }
  std::printf("%-48s %7" PRId64 " tris %7" PRId64 " rays%s\n", name.c_str(), c.scene.triangle_count(), n, summary.c_str());
  api.tree_release(tree);
}

// Calls that must fail cleanly: their status and message are part of the results.
void run_api_errors(Run& run) {
  const SlApi& api = run.api;
  const float vertices[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const int32_t good[3] = {0, 1, 2}, out_of_range[3] = {0, 1, 5}, negative[3] = {0, -1, 2};
  SlBuildOptions options;
  api.build_options_default(&options);
  options.threads = 1;
  std::vector<int32_t> statuses;
  std::string messages;
  auto note = [&](int32_t status) {
    statuses.push_back(status);
    messages += std::to_string(status) + ": " + (status == SL_OK ? std::string() : last_error(api)) + "\n";
  };
  SlTree* tree = nullptr;
  note(api.tree_build(vertices, 3, out_of_range, 1, &options, nullptr, &tree));
  note(api.tree_build(vertices, 3, negative, 1, &options, nullptr, &tree));
  note(api.tree_build(vertices, 3, good, -1, &options, nullptr, &tree));
  note(api.tree_build(nullptr, 3, good, 1, &options, nullptr, &tree));
  note(api.tree_build(vertices, 3, good, 1, &options, nullptr, nullptr));
  SlBuildOptions bad = options;
  bad.empty_bonus = 1.5f;
  note(api.tree_build(vertices, 3, good, 1, &bad, nullptr, &tree));
  bad = options;
  bad.traversal_cost = -1;
  note(api.tree_build(vertices, 3, good, 1, &bad, nullptr, &tree));
  tree = nullptr;
  note(api.tree_build(vertices, 3, good, 1, &options, nullptr, &tree));
  const float o[3] = {0.25f, 0.25f, 1}, d[3] = {0, 0, -1}, t0 = 0, t1 = 2;
  float t = 0, u = 0, v = 0;
  int32_t prim = 0;
  uint8_t occluded = 0;
  note(api.intersect(nullptr, 1, o, d, &t0, 0, &t1, 0, 0, 1, &t, &prim, &u, &v, nullptr));
  note(api.intersect(tree, 1, o, d, &t0, 0, &t1, 0, 7, 1, &t, &prim, &u, &v, nullptr));
  note(api.intersect(tree, 1, o, d, &t0, 0, &t1, 0, 0, 1, nullptr, &prim, &u, &v, nullptr));
  note(api.intersect(tree, -1, o, d, &t0, 0, &t1, 0, 0, 1, &t, &prim, &u, &v, nullptr));
  note(api.intersect(tree, 1, o, d, &t0, 2, &t1, 0, 0, 1, &t, &prim, &u, &v, nullptr));
  note(api.occluded(tree, 1, o, d, &t0, 0, &t1, 0, 0, 1, nullptr, nullptr));
  note(api.tree_stats(tree, nullptr));
  // Progress: a finished batch counts every ray; a batch cancelled up front stops.
  SlProgress progress{};
  note(api.intersect(tree, 1, o, d, &t0, 0, &t1, 0, 0, 1, &t, &prim, &u, &v, &progress));
  const int64_t done = progress.done;
  SlProgress cancelled{};
  cancelled.cancel = 1;
  note(api.occluded(tree, 1, o, d, &t0, 0, &t1, 0, 0, 1, &occluded, &cancelled));
  api.tree_release(tree);
  api.tree_release(nullptr);
  run.out.add("api/statuses", statuses.data(), statuses.size());
  run.out.add("api/progress_done", &done, 1);
  run.out.add_text("api/messages", messages);
  std::printf("%-48s %zu calls, statuses:", "api_errors", statuses.size());
  for (int32_t s : statuses) std::printf(" %d", s);
  std::printf("\n");
}

int usage() {
  std::fprintf(stderr,
               "usage: sl_driver run LIBRARY OUT [--seed N] [--scale N] [--hard-only]\n"
               "       sl_driver compare A B\n");
  return 1;
}

int command_run(int argc, char** argv) {
  if (argc < 4) return usage();
  uint64_t seed = kDefaultSeed;
  int scale = 1;
  bool hard_only = false;
  for (int i = 4; i < argc; ++i) {
    if (std::strcmp(argv[i], "--hard-only") == 0) hard_only = true;
    else if (i + 1 < argc && std::strcmp(argv[i], "--seed") == 0) seed = std::strtoull(argv[++i], nullptr, 0);
    else if (i + 1 < argc && std::strcmp(argv[i], "--scale") == 0) scale = std::atoi(argv[++i]);
    else return usage();
  }
  if (scale < 1) return usage();
  Run run;
  std::string error;
  if (!load_api(argv[2], run.api, error)) {
    std::fprintf(stderr, "sl_driver: %s\n", error.c_str());
    return 1;
  }
  if (run.api.abi_version() != SL_ABI_VERSION) {
    std::fprintf(stderr, "sl_driver: %s has ABI %d, the driver expects %d\n", argv[2], run.api.abi_version(), SL_ABI_VERSION);
    return 1;
  }
  std::printf("sl_driver: %s (%s), seed 0x%" PRIx64 ", scale %d\n", argv[2], run.api.version_string(), seed, scale);
  for (const Case& c : hard_cases()) run_case(run, c);
  if (!hard_only)
    for (const Case& c : random_cases(seed, scale)) run_case(run, c);
  run_api_errors(run);
  if (!run.out.save(argv[3], error)) {
    std::fprintf(stderr, "sl_driver: %s\n", error.c_str());
    return 1;
  }
  std::printf("sl_driver: wrote %zu records to %s\n", run.out.records(), argv[3]);
  if (run.self_check_failures) {
    std::printf("sl_driver: %d self-check failures\n", run.self_check_failures);
    return 3;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "run") == 0) return command_run(argc, argv);
  if (argc == 4 && std::strcmp(argv[1], "compare") == 0) {
    const int64_t differing = compare_files(argv[2], argv[3]);
    return differing == 0 ? 0 : 2;
  }
  return usage();
}
