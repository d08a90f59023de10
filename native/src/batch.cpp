// SPDX-License-Identifier: GPL-3.0-or-later
#include "batch.h"

#include <algorithm>
#include <atomic>
#include <system_error>
#include <thread>
#include <vector>

#include "traverse.h"

namespace sl {
namespace {

constexpr int64_t kChunk = 1024;

// Runs `body(begin, end)` over [0, count) in chunks on up to `threads` threads.
template <class Body>
bool parallel_chunks(int64_t count, int threads, SlProgress* progress, Body body) {
  std::atomic<int64_t> next{0};
  std::atomic<bool> cancelled{false};
  auto worker = [&] {
    for (;;) {
      if (progress && __atomic_load_n(&progress->cancel, __ATOMIC_RELAXED)) {
        cancelled = true;
        return;
      }
      const int64_t begin = next.fetch_add(kChunk);
      if (begin >= count) return;
      const int64_t end = std::min(count, begin + kChunk);
      body(begin, end);
      if (progress) __atomic_fetch_add(&progress->done, end - begin, __ATOMIC_RELAXED);
    }
  };
  const int64_t chunks = (count + kChunk - 1) / kChunk;
  int n = int(std::min<int64_t>(threads, chunks));
  std::vector<std::thread> pool;
  pool.reserve(size_t(n > 1 ? n - 1 : 0));  // may throw, but before any thread runs
  for (int i = 1; i < n; ++i) {
    try {
      pool.emplace_back(worker);
    } catch (...) {
      break;  // fewer threads than asked (no thread to be had): the others share the work
    }
  }
  worker();
  for (auto& th : pool) th.join();
  return !cancelled;
}

inline float bound(const float* values, int64_t stride, int64_t i) { return values[stride * i]; }

}  // namespace

bool run_intersect(const Tree& tree, const RayBatch& batch, const HitOutputs& out, int threads, SlProgress* progress) {
  return parallel_chunks(batch.count, threads, progress, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      Ray r;
      ClosestHit q(kInf);
      if (setup_ray(r, batch.origins + 3 * i, batch.directions + 3 * i, bound(batch.tmin, batch.tmin_stride, i),
                    bound(batch.tmax, batch.tmax_stride, i))) {
        q.limit = r.tmax;  // in the ray's scaled units, as every t inside the traversal
        traverse(tree, r, q, batch.algorithm);
      }
      out.t[i] = q.prim >= 0 ? q.t_user : kInf;
      out.prim[i] = q.prim;
      if (out.u) out.u[i] = q.prim >= 0 ? q.u : 0.0f;
      if (out.v) out.v[i] = q.prim >= 0 ? q.v : 0.0f;
    }
  });
}

bool run_occluded(const Tree& tree, const RayBatch& batch, uint8_t* out, int threads, SlProgress* progress) {
  return parallel_chunks(batch.count, threads, progress, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      Ray r;
      AnyHit q;
      if (setup_ray(r, batch.origins + 3 * i, batch.directions + 3 * i, bound(batch.tmin, batch.tmin_stride, i),
                    bound(batch.tmax, batch.tmax_stride, i)))
        traverse(tree, r, q, batch.algorithm);
      out[i] = q.hit ? 1 : 0;
    }
  });
}

}  // namespace sl
