// SPDX-License-Identifier: GPL-3.0-or-later
// Ray batches over all cores: rays are handed out in fixed chunks from an atomic counter, so
// every ray's answer is the same whatever the thread count; the progress counter advances by
// chunks and the cancel flag is read between chunks.
#pragma once
#include <cstdint>
#include <vector>

#include "kdtree.h"
#include "ray_order.h"

namespace sl {

struct RayBatch {
  int64_t count;
  const float* origins;
  const float* directions;
  const float* tmin;
  int64_t tmin_stride;
  const float* tmax;
  int64_t tmax_stride;
  int algorithm;
};

struct HitOutputs {
  float* t;
  int32_t* prim;
  float* u;  // may be null
  float* v;  // may be null
};

// Rays per TA_B packet on this CPU, 8 or 4 (sl_packet_lanes); read once per process.
int packet_lanes();

// The order run_intersect and run_occluded trace the batch in, and whether they try packets
// (ray_order.h), made on up to `threads` threads: the same for any number. Uses count,
// origins and directions only.
TraceOrder trace_order(const Tree& tree, const RayBatch& batch, int threads);

// Both return false when cancelled. They throw std::bad_alloc / std::system_error only if
// not even one thread can be had.
bool run_intersect(const Tree& tree, const RayBatch& batch, const HitOutputs& out, int threads, SlProgress* progress);
bool run_occluded(const Tree& tree, const RayBatch& batch, uint8_t* out, int threads, SlProgress* progress);

}  // namespace sl
