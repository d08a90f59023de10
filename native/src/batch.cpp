// SPDX-License-Identifier: GPL-3.0-or-later
#include "batch.h"

#include <algorithm>
#include <atomic>
#include <system_error>
#include <thread>
#include <vector>

#include "packet.h"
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

// Origins of a packet lie within this distance of each other on every axis: 1/8 of the
// scene's largest extent keeps neighbouring receivers of a bake together (they share most
// leaves), and leaves scattered shadow rays one by one (they would share almost none).
// Callgrind on random-order shadow rays: 1/8 costs 0.1 % more instructions than 1/64, no
// limit at all 2 to 3 % more.
float packet_spread(const Tree& tree) {
  float extent = 0.0f;
  for (int k = 0; k < 3; ++k) extent = max_f(extent, tree.bounds.hi[k] - tree.bounds.lo[k]);
  return extent / 8.0f;
}

// Sets up rays first .. first + count of the batch; bit i of the result says ray first + i is
// valid (setup_ray: it can hit something).
unsigned setup_rays(const RayBatch& batch, int64_t first, int count, Ray* rays) {
  unsigned valid = 0;
  for (int j = 0; j < count; ++j) {
    const int64_t i = first + j;
    if (setup_ray(rays[j], batch.origins + 3 * i, batch.directions + 3 * i, bound(batch.tmin, batch.tmin_stride, i),
                  bound(batch.tmax, batch.tmax_stride, i)))
      valid |= 1u << j;
  }
  return valid;
}

// Runs the rays [begin, end) with a fresh Query each and calls write(i, query) for every ray:
// groups of four that make a packet walk together (TA_B), the others one at a time.
template <class Query, class Write>
void run_rays(const Tree& tree, const RayBatch& batch, int64_t begin, int64_t end, float spread, Write write) {
  const bool packets = batch.algorithm == SL_ALGORITHM_TA_B;  // traverse() takes TA_B_SINGLE as TA_B
  RayPacket p;
  for (int64_t i = begin; i < end;) {
    const int count = int(std::min<int64_t>(4, end - i));
    const unsigned valid = setup_rays(batch, i, count, p.ray);
    if (packets && count == 4 && valid == 15u && make_packet(p, spread)) {
      PacketQuery<Query> q;
      for (int j = 0; j < 4; ++j) q.lane[j].set_limit(p.ray[j].tmax);
      traverse_ta_b_packet(tree, p, q);
      for (int j = 0; j < 4; ++j) write(i + j, q.lane[j]);
    } else {
      for (int j = 0; j < count; ++j) {
        Query q;
        if (valid & (1u << j)) {
          q.set_limit(p.ray[j].tmax);
          traverse(tree, p.ray[j], q, batch.algorithm);
        }
        write(i + j, q);
      }
    }
    i += count;
  }
}

}  // namespace

bool run_intersect(const Tree& tree, const RayBatch& batch, const HitOutputs& out, int threads, SlProgress* progress) {
  const float spread = packet_spread(tree);
  return parallel_chunks(batch.count, threads, progress, [&](int64_t begin, int64_t end) {
    run_rays<ClosestHit>(tree, batch, begin, end, spread, [&](int64_t i, const ClosestHit& q) {
      out.t[i] = q.prim >= 0 ? q.t_user : kInf;
      out.prim[i] = q.prim;
      if (out.u) out.u[i] = q.prim >= 0 ? q.u : 0.0f;
      if (out.v) out.v[i] = q.prim >= 0 ? q.v : 0.0f;
    });
  });
}

bool run_occluded(const Tree& tree, const RayBatch& batch, uint8_t* out, int threads, SlProgress* progress) {
  const float spread = packet_spread(tree);
  return parallel_chunks(batch.count, threads, progress, [&](int64_t begin, int64_t end) {
    run_rays<AnyHit>(tree, batch, begin, end, spread, [&](int64_t i, const AnyHit& q) { out[i] = q.hit ? 1 : 0; });
  });
}

}  // namespace sl
