// SPDX-License-Identifier: GPL-3.0-or-later
// The order a batch's rays are traced in. Rays handed over in random order (shadow rays from
// area-weighted surface samples, a bake's receivers in vertex order) are traced in an order
// where neighbours start close together and head the same way: they then share cached nodes
// and triangles, and form packets (packet.h). An image's rays in row order (a camera's, one
// per pixel) are traced by 8x8 tiles, so a packet covers a block of pixels rather than a strip
// of a row. Every ray's answer is its own whatever the order, so the caller sees no difference
// but the time.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "common.h"
#include "team.h"

namespace sl {
struct RayBatch;
}

namespace sl {

struct TraceOrder {
  // The positions of the batch's rays in the order they should be traced, or empty where the
  // given order is kept: coherent already (most neighbours could share a packet) and no image
  // in row order, incoherent in any order (random rays), or too small to gain.
  std::vector<uint32_t> positions;
  // False where neighbours would rarely share a packet in any order (random rays): the rays
  // then go one at a time without trying (+0 to +1.6 % on random rays, in-process A/B).
  bool packets = true;
  // True where the positions are a sort's, so neighbours in the trace order lie anywhere in
  // the caller's arrays (run_rays then copies each chunk's inputs in trace order first).
  bool sorted = false;
};

// The order of one batch. The constructor chooses it from a sample of the rays (serial, and
// cheap) and allocates what it needs; lay_out then makes it with a team of threads (a sort of
// 50k rays takes about a millisecond on one), so the threads that trace the batch sort it
// first. SIGHTLINE_RAY_ORDER=input in the environment keeps the given order (for A/B runs),
// =sorted sorts every batch of 256 rays or more (for the fuzzer).
class RayOrdering {
 public:
  // `members`: the most members lay_out may be called by.
  RayOrdering(const RayBatch& batch, const Box& bounds, float spread, int members);
  ~RayOrdering();
  RayOrdering(const RayOrdering&) = delete;
  RayOrdering& operator=(const RayOrdering&) = delete;

  // Every member of the team calls it; it returns after a sync, with order() complete.
  // Does not throw.
  void lay_out(Team& team);
  const TraceOrder& order() const { return order_; }
  TraceOrder take() { return std::move(order_); }

 private:
  struct Job;
  const RayBatch& batch_;
  TraceOrder order_;
  std::unique_ptr<Job> job_;  // null where the batch keeps its order
};

// The same in one call, on up to `threads` threads.
TraceOrder coherent_order(const RayBatch& batch, const Box& bounds, float spread, int threads);

}  // namespace sl
