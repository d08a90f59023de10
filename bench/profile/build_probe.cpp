// SPDX-License-Identifier: GPL-3.0-or-later
// Build probe: builds the kd-tree from the native sources (not the shared library) over a
// raw scene and prints the thread-CPU build time and a hash of the tree, so that a faster
// build can be checked to give the same tree bit for bit. Also the target for callgrind.
//
//   build_probe PREFIX [RUNS] [key=value ...]
// PREFIX.V holds float32 vertices (n x 3), PREFIX.T int32 triangles (m x 3). Keys:
// ct, ci, cl, dup, bonus, leaf, depth, perfect, threads, rays (the SlBuildOptions fields: cl
// leaf_cost, dup duplicate_cost, leaf max_leaf_size, rays expected_rays; threads=1 unless
// given). Prints: triangles, median CPU seconds, median and least CPU s per million triangles,
// hashes, stats.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>
#include <time.h>

#include "kdtree.h"
#include "sightline_kd.h"

// The handle as capi.cpp defines it, to reach the tree for hashing.
struct SlTree {
  sl::Tree tree;
};

namespace {

// Process CPU seconds: the machine is shared, wall time is not what the build spent (the
// build's own threads, if any, count too).
double cpu_now() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

template <class T>
bool read_all(const std::string& path, std::vector<T>& out) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  std::fseek(f, 0, SEEK_END);
  long size = std::ftell(f);
  std::fseek(f, 0, SEEK_SET);
  out.resize(size_t(size) / sizeof(T));
  bool ok = std::fread(out.data(), sizeof(T), out.size(), f) == out.size();
  std::fclose(f);
  return ok;
}

// FNV-1a over raw bytes: enough to tell two trees apart.
struct Hash {
  uint64_t h = 1469598103934665603ull;
  void add(const void* p, size_t n) {
    const unsigned char* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  template <class T>
  void add(const T& v) { add(&v, sizeof v); }
};

// raw: the nodes as stored. Otherwise an empty leaf's word (never read: it has no list) is
// hashed as 0, because the threaded build leaves it relative to its subtree's list.
uint64_t tree_hash(const sl::Tree& t, bool raw) {
  Hash h;
  for (sl::KdNode n : t.nodes) {
    if (!raw && n.is_leaf() && n.prim_count() == 0) n.word = 0;
    h.add(n);
  }
  h.add(t.leaf_prims.data(), t.leaf_prims.size() * sizeof(uint32_t));
  SlTreeStats s = t.stats;
  s.build_seconds = 0;
  h.add(s);
  return h.h;
}

bool set_option(SlBuildOptions& o, const char* arg) {
  const char* eq = std::strchr(arg, '=');
  if (!eq) return false;
  std::string key(arg, eq);
  double v = std::atof(eq + 1);
  if (key == "ct") o.traversal_cost = float(v);
  else if (key == "ci") o.intersection_cost = float(v);
  else if (key == "cl") o.leaf_cost = float(v);
  else if (key == "dup") o.duplicate_cost = float(v);
  else if (key == "bonus") o.empty_bonus = float(v);
  else if (key == "leaf") o.max_leaf_size = int32_t(v);
  else if (key == "depth") o.max_depth = int32_t(v);
  else if (key == "perfect") o.perfect_splits = int32_t(v);
  else if (key == "threads") o.threads = int32_t(v);
  else if (key == "rays") o.expected_rays = v;
  else return false;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: build_probe PREFIX [RUNS] [key=value ...]\n");
    return 2;
  }
  std::vector<float> V;
  std::vector<int32_t> T;
  if (!read_all(std::string(argv[1]) + ".V", V) || !read_all(std::string(argv[1]) + ".T", T)) {
    std::fprintf(stderr, "cannot read %s.V / .T\n", argv[1]);
    return 2;
  }
  int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 1;
  SlBuildOptions opt;
  sl_build_options_default(&opt);
  opt.threads = 1;
  for (int i = 3; i < argc; ++i)
    if (!set_option(opt, argv[i])) {
      std::fprintf(stderr, "bad option %s\n", argv[i]);
      return 2;
    }
  std::vector<double> seconds;
  uint64_t hash = 0, empty_word_hash = 0;
  SlTreeStats stats{};
  for (int r = 0; r < runs; ++r) {
    SlTree* tree = nullptr;
    const double t0 = cpu_now();
    SlStatus s = sl_tree_build(V.data(), int64_t(V.size() / 3), T.data(), int64_t(T.size() / 3), &opt, nullptr, &tree);
    const double t1 = cpu_now();
    if (s != SL_OK) {
      std::fprintf(stderr, "build failed: %s\n", sl_last_error());
      return 1;
    }
    const uint64_t h = tree_hash(tree->tree, true);
    empty_word_hash = tree_hash(tree->tree, false);
    if (r > 0 && h != hash) {
      std::fprintf(stderr, "hash differs between runs\n");
      return 1;
    }
    hash = h;
    stats = tree->tree.stats;
    seconds.push_back(t1 - t0);
    sl_tree_release(tree);
  }
  std::sort(seconds.begin(), seconds.end());
  const double median = seconds[seconds.size() / 2];
  const double mtris = double(T.size() / 3) * 1e-6;
  std::printf("%zu tris  cpu %.4f s  %.3f s/Mtri  min %.3f s/Mtri  hash %016llx  hash0 %016llx  nodes %lld leaves %lld refs %lld depth %lld sah %.6f\n",
              T.size() / 3, median, median / mtris, seconds[0] / mtris, (unsigned long long)hash,
              (unsigned long long)empty_word_hash, (long long)stats.nodes,
              (long long)stats.leaves, (long long)stats.triangle_refs, (long long)stats.max_depth, stats.sah_cost);
  return 0;
}
