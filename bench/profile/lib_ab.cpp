// SPDX-License-Identifier: GPL-3.0-or-later
// In-process A/B of sightline_kd builds: loads each library given (dlopen, so two builds of
// the same library can sit side by side), builds its tree on one thread, then runs the same
// query on each in turn, round after round, and prints the best thread-CPU Mrays/s of each, its
// ratio to the first, and the median over the rounds of its speed over the first's in the same
// round. Interleaving the rounds in one process lets the shared machine's drift hit every build
// alike; every other round runs the builds in reverse order, so neither goes first always.
// With the query `build` it times the tree's build instead (one thread, default options;
// the algorithm is not used), and prints seconds per million triangles.
//
//   lib_ab DIR intersect|occluded|build ta_b|ta_a|ta_b_single ROUNDS LIB_A.so LIB_B.so ...
//
// DIR is a benchmark folder (V.f32 T.i32 O.f32 D.f32 tmin.f32 tmax.f32: bench/README.md).
#include <dlfcn.h>
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "../embree_harness/rayio.h"
#include "sightline_kd.h"

namespace {

double thread_seconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Library {
  decltype(&sl_abi_version) abi_version = nullptr;
  decltype(&sl_build_options_default) options = nullptr;
  decltype(&sl_tree_build) build = nullptr;
  decltype(&sl_intersect) intersect = nullptr;
  decltype(&sl_occluded) occluded = nullptr;
  decltype(&sl_tree_release) release = nullptr;
  // The library's defaults, one thread; zeroed first so that the fields an older library does
  // not know (appended since its ABI) are 0, and never read by it.
  SlBuildOptions build_options{};
  SlTree* tree = nullptr;
  double best = 1e30;
  std::vector<double> seconds;  // per round
};

double median(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  const size_t m = x.size() / 2;
  return x.size() % 2 ? x[m] : 0.5 * (x[m - 1] + x[m]);
}

template <class F>
void resolve(void* handle, const char* name, F& out, const char* path) {
  out = reinterpret_cast<F>(dlsym(handle, name));
  if (!out) {
    std::fprintf(stderr, "%s has no %s\n", path, name);
    std::exit(2);
  }
}

int algorithm_of(const char* name) {
  if (!std::strcmp(name, "ta_b")) return SL_ALGORITHM_TA_B;
  if (!std::strcmp(name, "ta_a")) return SL_ALGORITHM_TA_A;
  if (!std::strcmp(name, "ta_b_single")) return SL_ALGORITHM_TA_B_SINGLE;
  std::fprintf(stderr, "unknown algorithm %s (ta_b, ta_a, ta_b_single)\n", name);
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 6) {
    std::fprintf(stderr, "usage: %s DIR intersect|occluded ta_b|ta_a|ta_b_single ROUNDS LIB...\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1], query = argv[2];
  const int algorithm = algorithm_of(argv[3]);
  const int rounds = std::atoi(argv[4]);
  if (query != "intersect" && query != "occluded" && query != "build") {
    std::fprintf(stderr, "query must be intersect, occluded or build, not %s\n", query.c_str());
    return 2;
  }
  const RayFolder f = read_ray_folder(dir);
  const auto &V = f.V, &O = f.O, &D = f.D, &tmin = f.tmin, &tmax = f.tmax;
  const auto& T = f.T;
  const int64_t n = int64_t(O.size() / 3);
  const int64_t tmin_stride = tmin.size() == 1 ? 0 : 1, tmax_stride = tmax.size() == 1 ? 0 : 1;
  std::vector<Library> libs;
  for (int i = 5; i < argc; ++i) {
    void* handle = dlopen(argv[i], RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      std::fprintf(stderr, "%s\n", dlerror());
      return 2;
    }
    Library lib;
    resolve(handle, "sl_abi_version", lib.abi_version, argv[i]);
    // A library newer than this harness's header would write options past the struct this
    // harness passes, and read the fields it lacks as garbage: rebuild the harness instead.
    // An older one reads a prefix of it (fields are only appended, each time with a new ABI).
    if (lib.abi_version() > SL_ABI_VERSION) {
      std::fprintf(stderr, "%s has ABI %d, newer than this harness's %d: rebuild it (make bench-lib-ab)\n", argv[i],
                   lib.abi_version(), SL_ABI_VERSION);
      return 2;
    }
    if (lib.abi_version() < SL_ABI_VERSION)
      std::fprintf(stderr, "note: %s has ABI %d (this harness %d): the options it lacks take no part\n", argv[i],
                   lib.abi_version(), SL_ABI_VERSION);
    resolve(handle, "sl_build_options_default", lib.options, argv[i]);
    resolve(handle, "sl_tree_build", lib.build, argv[i]);
    resolve(handle, "sl_intersect", lib.intersect, argv[i]);
    resolve(handle, "sl_occluded", lib.occluded, argv[i]);
    resolve(handle, "sl_tree_release", lib.release, argv[i]);
    lib.options(&lib.build_options);
    lib.build_options.threads = 1;
    if (lib.build(V.data(), int64_t(V.size() / 3), T.data(), int64_t(T.size() / 3), &lib.build_options, nullptr,
                  &lib.tree)) {
      std::fprintf(stderr, "%s: the build failed\n", argv[i]);
      return 1;
    }
    libs.push_back(lib);
  }
  std::vector<float> t(n), u(n), v(n);
  std::vector<int32_t> prim(n);
  std::vector<uint8_t> occluded(n);
  for (int r = 0; r < rounds; ++r)
    for (size_t j = 0; j < libs.size(); ++j) {
      Library& lib = libs[r % 2 ? libs.size() - 1 - j : j];
      const double start = thread_seconds();
      if (query == "build") {
        SlTree* tree = nullptr;
        if (lib.build(V.data(), int64_t(V.size() / 3), T.data(), int64_t(T.size() / 3), &lib.build_options, nullptr,
                      &tree)) {
          std::fprintf(stderr, "the build failed\n");
          return 1;
        }
        lib.release(tree);
      } else if (query == "intersect")
        lib.intersect(lib.tree, n, O.data(), D.data(), tmin.data(), tmin_stride, tmax.data(), tmax_stride, algorithm, 1,
                      t.data(), prim.data(), u.data(), v.data(), nullptr);
      else
        lib.occluded(lib.tree, n, O.data(), D.data(), tmin.data(), tmin_stride, tmax.data(), tmax_stride, algorithm, 1,
                     occluded.data(), nullptr);
      const double seconds = thread_seconds() - start;
      lib.seconds.push_back(seconds);
      if (seconds < lib.best) lib.best = seconds;
    }
  std::printf("%-28s", dir.substr(dir.find_last_of('/') + 1).c_str());
  if (query == "build")
    for (const Library& lib : libs) std::printf(" %.3f", lib.best / double(T.size() / 3) * 1e6);
  else
    for (const Library& lib : libs) std::printf(" %.3f", double(n) / lib.best * 1e-6);
  std::printf(query == "build" ? "  s per M triangles (best); speed ratios to the first:" : "  Mrays/s; ratios to the first:");
  for (const Library& lib : libs) std::printf(" %.3f", libs[0].best / lib.best);
  std::printf("; median of the rounds' ratios:");
  for (const Library& lib : libs) {
    std::vector<double> ratio;
    for (int r = 0; r < rounds; ++r) ratio.push_back(libs[0].seconds[size_t(r)] / lib.seconds[size_t(r)]);
    std::printf(" %.3f", median(ratio));
  }
  std::printf("\n");
  return 0;
}
