// SPDX-License-Identifier: GPL-3.0-or-later
// One pass of sightline's C API over a benchmark folder, on one thread: the callgrind target
// of bench/profile/instructions.py (which counts the instructions inside sl_intersect /
// sl_occluded, as it counts Embree's inside rtcIntersect1 / rtcOccluded1).
//
//   trace DIR intersect|occluded ta_b|ta_b_single|ta_a
// Builds with the default options and prints the rays traced and an FNV-1a hash of the answers.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "../embree_harness/rayio.h"
#include "sightline_kd.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s DIR intersect|occluded ta_b|ta_b_single|ta_a\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1], query = argv[2], algorithm = argv[3];
  const int alg = algorithm == "ta_a" ? SL_ALGORITHM_TA_A
                  : algorithm == "ta_b_single" ? SL_ALGORITHM_TA_B_SINGLE
                  : algorithm == "ta_b" ? SL_ALGORITHM_TA_B : -1;
  if (alg < 0 || (query != "intersect" && query != "occluded")) {
    std::fprintf(stderr, "unknown query %s or algorithm %s\n", query.c_str(), algorithm.c_str());
    return 2;
  }
  const RayFolder f = read_ray_folder(dir);
  const int64_t n = int64_t(f.O.size() / 3);
  if (f.D.size() != f.O.size() || int64_t(f.tmin.size()) != n || int64_t(f.tmax.size()) != n) {
    std::fprintf(stderr, "ray arrays disagree in length\n");
    return 2;
  }
  if (sl_abi_version() != SL_ABI_VERSION) {  // a stale binary would misread the options
    std::fprintf(stderr, "the library has ABI %d, this binary %d: rebuild it (make build/bench/trace)\n",
                 sl_abi_version(), SL_ABI_VERSION);
    return 2;
  }
  SlBuildOptions options;
  sl_build_options_default(&options);
  options.threads = 1;
  SlTree* tree = nullptr;
  if (sl_tree_build(f.V.data(), int64_t(f.V.size() / 3), f.T.data(), int64_t(f.T.size() / 3), &options, nullptr,
                    &tree) != SL_OK) {
    std::fprintf(stderr, "build failed: %s\n", sl_last_error());
    return 1;
  }
  std::vector<float> t(size_t(n), 0.0f), u(size_t(n), 0.0f), v(size_t(n), 0.0f);
  std::vector<int32_t> prim(size_t(n), 0);
  std::vector<uint8_t> occ(size_t(n), 0);
  SlStatus status;
  if (query == "intersect")
    status = sl_intersect(tree, n, f.O.data(), f.D.data(), f.tmin.data(), 1, f.tmax.data(), 1, alg, 1, t.data(),
                          prim.data(), u.data(), v.data(), nullptr);
  else
    status = sl_occluded(tree, n, f.O.data(), f.D.data(), f.tmin.data(), 1, f.tmax.data(), 1, alg, 1, occ.data(),
                         nullptr);
  if (status != SL_OK) {
    std::fprintf(stderr, "query failed: %s\n", sl_last_error());
    return 1;
  }
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* p, size_t bytes) {
    for (size_t i = 0; i < bytes; ++i) {
      h ^= static_cast<const unsigned char*>(p)[i];
      h *= 1099511628211ull;
    }
  };
  if (query == "intersect") {
    mix(t.data(), 4 * size_t(n));
    mix(prim.data(), 4 * size_t(n));
  } else {
    mix(occ.data(), size_t(n));
  }
  std::printf("%lld rays, hash %016llx\n", (long long)n, (unsigned long long)h);
  sl_tree_release(tree);
  return 0;
}
