// SPDX-License-Identifier: GPL-3.0-or-later
#include "batch.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <system_error>
#include <vector>

#include "packet.h"
#include "traverse.h"

namespace sl {
namespace {

constexpr int64_t kChunk = 1024;

// The threads for a batch of `count` rays: no more than there are chunks.
int team_size(int64_t count, int threads) {
  return int(std::max<int64_t>(1, std::min<int64_t>(threads, (count + kChunk - 1) / kChunk)));
}

// Runs on up to `threads` threads: first they lay out the batch's order together, then run
// `body(member, begin, end)` over the positions [0, count) of that order in chunks taken from
// a counter (member: the thread's rank in the team). False when cancelled.
template <class Body>
bool parallel_chunks(int64_t count, int threads, RayOrdering& ordering, SlProgress* progress, Body body) {
  std::atomic<int64_t> next{0};
  std::atomic<bool> cancelled{false};
  run_team(threads, [&](Team& team) {
    ordering.lay_out(team);
    for (;;) {
      if (progress && __atomic_load_n(&progress->cancel, __ATOMIC_RELAXED)) {
        cancelled = true;
        return;
      }
      const int64_t begin = next.fetch_add(kChunk);
      if (begin >= count) return;
      const int64_t end = std::min(count, begin + kChunk);
      body(team.rank(), begin, end);
      if (progress) __atomic_fetch_add(&progress->done, end - begin, __ATOMIC_RELAXED);
    }
  });
  return !cancelled;
}

inline float bound(const float* values, int64_t stride, int64_t i) { return values[stride * i]; }

// One chunk's ray inputs, copied in trace order from a sorted batch (TraceOrder::sorted). A
// sorted batch's neighbours lie anywhere in the caller's arrays, and read one group at a time
// inside the trace loop, their origins, directions and bounds cost shadow rays 6 to 16 % of
// their speed (in-process A/B; bench/README.md, "A sorted chunk's inputs in trace order").
struct ChunkInputs {
  float origins[3 * kChunk], directions[3 * kChunk], tmin[kChunk], tmax[kChunk];

  // Rays at positions [begin, end) of the order, as a batch of their own (its ray p - begin).
  RayBatch gather(const RayBatch& batch, const uint32_t* order, int64_t begin, int64_t end) {
    for (int64_t p = begin; p < end; ++p) {
      const int64_t i = order[p], k = p - begin;
      for (int c = 0; c < 3; ++c) {
        origins[3 * k + c] = batch.origins[3 * i + c];
        directions[3 * k + c] = batch.directions[3 * i + c];
      }
      tmin[k] = bound(batch.tmin, batch.tmin_stride, i);
      tmax[k] = bound(batch.tmax, batch.tmax_stride, i);
    }
    RayBatch chunk = batch;
    chunk.count = end - begin;
    chunk.origins = origins;
    chunk.directions = directions;
    chunk.tmin = tmin;
    chunk.tmax = tmax;
    chunk.tmin_stride = chunk.tmax_stride = 1;
    return chunk;
  }
};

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

// Sets up the batch's rays at[0 .. count), with the tree's choice of t (precise_t); bit j of
// the result says ray at[j] is valid (setup_ray: it can hit something).
unsigned setup_rays(const Tree& tree, const RayBatch& batch, const int64_t* at, int count, Ray* rays) {
  unsigned valid = 0;
  for (int j = 0; j < count; ++j) {
    const int64_t i = at[j];
    if (setup_ray(rays[j], batch.origins + 3 * i, batch.directions + 3 * i, bound(batch.tmin, batch.tmin_stride, i),
                  bound(batch.tmax, batch.tmax_stride, i)))
      valid |= 1u << j;
    rays[j].fast_t = tree.options.precise_t == 0;
    rays[j].exact_edges = tree.options.exact_edges != 0;
  }
  return valid;
}

// Traces one packet's rays with a fresh Query each and calls write(ids[i], query).
template <class Query, class L, class Write>
SL_LANES_INLINE void trace_packet(const Tree& tree, const RayPacket<L>& p, const int64_t* ids, Write& write) {
  PacketQuery<Query, L> q;
  for (int j = 0; j < L::kWidth; ++j) {
    q.lane[j].set_limit(p.ray[j].tmax);
    q.lane[j].set_tree(tree);
  }
  traverse_ta_b_packet(tree, p, q);
  for (int j = 0; j < L::kWidth; ++j) write(ids[j], q.lane[j]);
}

#if SL_EIGHT_LANES
// Eight lanes in AVX2 registers: the packet walk is inlined here, so this function (and only
// this one) holds AVX2 instructions, reached only when packet_lanes() said the CPU has them.
template <class Query, class Write>
__attribute__((target("avx2"))) bool trace_eight(const Tree& tree, const Ray* rays, float spread, const int64_t* ids,
                                                 Write& write) {
  RayPacket<Lanes8> p;
  if (!make_packet(p, rays, spread)) return false;
  trace_packet<Query>(tree, p, ids, write);
  return true;
}
#endif

// Runs the rays at positions [begin, end) of the trace order (the batch's own order where it
// has no positions) with a fresh Query each and calls write(i, query) for every ray i: groups
// of eight, or of four, that make a packet walk together (TA_B, where the order expects
// packets), the others one at a time. `inputs` holds a sorted order's chunk (else null).
template <class Query, class Write>
void run_rays(const Tree& tree, const RayBatch& batch, const TraceOrder& trace, int64_t begin, int64_t end,
              float spread, ChunkInputs* inputs, Write write) {
  // traverse() takes TA_B_SINGLE as TA_B
  const bool packets = batch.algorithm == SL_ALGORITHM_TA_B && trace.packets;
  const uint32_t* order = trace.positions.empty() ? nullptr : trace.positions.data();
  const int group = packets && packet_lanes() == 8 ? 8 : 4;
  // Where the rays' inputs are read: the chunk's copy (ray p - begin), or the batch (ray id).
  const RayBatch source = inputs ? inputs->gather(batch, order, begin, end) : batch;
  Ray rays[8];
  int64_t ids[8], at[8];
  for (int64_t i = begin; i < end;) {
    const int count = int(std::min<int64_t>(group, end - i));
    for (int j = 0; j < count; ++j) {
      ids[j] = order ? int64_t(order[i + j]) : i + j;
      at[j] = inputs ? i + j - begin : ids[j];
    }
    const unsigned valid = setup_rays(tree, source, at, count, rays);
#if SL_EIGHT_LANES
    if (count == 8 && valid == 255u && trace_eight<Query>(tree, rays, spread, ids, write)) {
      i += count;
      continue;
    }
#endif
    for (int h = 0; h < count; h += 4) {  // by fours
      const int n = std::min(4, count - h);
      RayPacket<Lanes4> p;
      if (packets && n == 4 && ((valid >> h) & 15u) == 15u && make_packet(p, rays + h, spread)) {
        trace_packet<Query>(tree, p, ids + h, write);
        continue;
      }
      for (int j = h; j < h + n; ++j) {
        Query q;
        q.set_tree(tree);
        if (valid & (1u << j)) {
          q.set_limit(rays[j].tmax);
          traverse(tree, rays[j], q, batch.algorithm);
        }
        write(ids[j], q);
      }
    }
    i += count;
  }
}

}  // namespace

// 8 where the CPU has AVX2 and this build has the eight-lane entry points (lanes.h), else 4.
// SIGHTLINE_PACKET_LANES=4 in the environment keeps four, so tests can compare both with the
// single-ray walk on one machine.
int packet_lanes() {
  static const int lanes = [] {
#if SL_EIGHT_LANES
    __builtin_cpu_init();
    const char* forced = std::getenv("SIGHTLINE_PACKET_LANES");
    if (forced && std::strcmp(forced, "4") == 0) return 4;
    return __builtin_cpu_supports("avx2") ? 8 : 4;
#else
    return 4;
#endif
  }();
  return lanes;
}

TraceOrder trace_order(const Tree& tree, const RayBatch& batch, int threads) {
  return coherent_order(batch, tree.bounds, packet_spread(tree), team_size(batch.count, threads));
}

namespace {

// A whole batch: its order laid out and its rays traced by one team of threads, each ray's
// answer handed to write(i, query).
template <class Query, class Write>
bool run_batch(const Tree& tree, const RayBatch& batch, int threads, SlProgress* progress, Write write) {
  const float spread = packet_spread(tree);
  const int members = team_size(batch.count, threads);
  RayOrdering ordering(batch, tree.bounds, spread, members);
  // Allocated here, before any thread runs (a member must not throw): one chunk per member.
  std::unique_ptr<ChunkInputs[]> inputs(ordering.order().sorted ? new ChunkInputs[size_t(members)] : nullptr);
  return parallel_chunks(batch.count, members, ordering, progress, [&](int member, int64_t begin, int64_t end) {
    run_rays<Query>(tree, batch, ordering.order(), begin, end, spread, inputs ? &inputs[member] : nullptr, write);
  });
}

}  // namespace

bool run_intersect(const Tree& tree, const RayBatch& batch, const HitOutputs& out, int threads, SlProgress* progress) {
  return run_batch<ClosestHit>(tree, batch, threads, progress, [&](int64_t i, const ClosestHit& q) {
    out.t[i] = q.prim >= 0 ? q.t_user : kInf;
    out.prim[i] = tree.caller_id(q.prim);
    if (out.u) out.u[i] = q.prim >= 0 ? q.u : 0.0f;
    if (out.v) out.v[i] = q.prim >= 0 ? q.v : 0.0f;
  });
}

bool run_occluded(const Tree& tree, const RayBatch& batch, uint8_t* out, int threads, SlProgress* progress) {
  return run_batch<AnyHit>(tree, batch, threads, progress,
                           [&](int64_t i, const AnyHit& q) { out[i] = q.hit ? 1 : 0; });
}

}  // namespace sl
