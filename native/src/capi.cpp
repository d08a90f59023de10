// SPDX-License-Identifier: GPL-3.0-or-later
// The C ABI: argument checks, status codes and the per-thread last-error message. Nothing
// thrown inside may cross it.
#include <cmath>
#include <cstring>
#include <exception>
#include <new>
#include <string>
#include <system_error>
#include <thread>

#include "batch.h"
#include "kdtree.h"
#include "sightline_kd.h"

namespace {

thread_local std::string g_last_error;

SlStatus fail(SlStatus status, const std::string& message) {
  g_last_error = message;
  return status;
}

// Runs `body`, turning every exception into a status and a message.
template <class Body>
SlStatus guarded(const char* what, Body body) {
  try {
    g_last_error.clear();
    return body();
  } catch (const sl::BuildCancelled&) {
    return fail(SL_ERROR_CANCELLED, std::string(what) + ": cancelled");
  } catch (const std::bad_alloc&) {
    return fail(SL_ERROR_OUT_OF_MEMORY, std::string(what) + ": out of memory");
  } catch (const std::length_error& e) {
    return fail(SL_ERROR_OUT_OF_MEMORY, std::string(what) + ": too large (" + e.what() + ")");
  } catch (const std::system_error& e) {
    const std::error_code c = e.code();
    if (c == std::errc::not_enough_memory || c == std::errc::resource_unavailable_try_again)
      return fail(SL_ERROR_OUT_OF_MEMORY, std::string(what) + ": out of memory (" + e.what() + ")");
    return fail(SL_ERROR_INTERNAL, std::string(what) + ": " + e.what());
  } catch (const std::exception& e) {
    return fail(SL_ERROR_INTERNAL, std::string(what) + ": " + e.what());
  } catch (...) {
    return fail(SL_ERROR_INTERNAL, std::string(what) + ": unknown error");
  }
}

int resolve_threads(int32_t threads) {
  if (threads > 0) return threads;
  unsigned hw = std::thread::hardware_concurrency();
  return hw ? int(hw) : 1;
}

SlStatus check_options(const SlBuildOptions& o) {
  if (!(std::isfinite(o.traversal_cost) && o.traversal_cost > 0))
    return fail(SL_ERROR_INVALID_ARGUMENT, "traversal_cost must be a finite number > 0");
  if (!(std::isfinite(o.intersection_cost) && o.intersection_cost > 0))
    return fail(SL_ERROR_INVALID_ARGUMENT, "intersection_cost must be a finite number > 0");
  if (!(std::isfinite(o.leaf_cost) && o.leaf_cost >= 0))
    return fail(SL_ERROR_INVALID_ARGUMENT, "leaf_cost must be a finite number >= 0");
  if (!(o.empty_bonus >= 0 && o.empty_bonus < 1))
    return fail(SL_ERROR_INVALID_ARGUMENT, "empty_bonus must be in [0, 1)");
  if (o.max_leaf_size < 0) return fail(SL_ERROR_INVALID_ARGUMENT, "max_leaf_size must be >= 0");
  if (o.max_depth < 0 || o.max_depth > 100)
    return fail(SL_ERROR_INVALID_ARGUMENT, "max_depth must be in [0, 100] (0 = automatic)");
  if (o.perfect_splits != 0 && o.perfect_splits != 1)
    return fail(SL_ERROR_INVALID_ARGUMENT, "perfect_splits must be 0 or 1");
  if (o.threads < 0) return fail(SL_ERROR_INVALID_ARGUMENT, "threads must be >= 0 (0 = all cores)");
  if (o.precise_t != 0 && o.precise_t != 1) return fail(SL_ERROR_INVALID_ARGUMENT, "precise_t must be 0 or 1");
  if (o.exact_edges != 0 && o.exact_edges != 1) return fail(SL_ERROR_INVALID_ARGUMENT, "exact_edges must be 0 or 1");
  if (!(std::isfinite(o.duplicate_cost) && o.duplicate_cost >= 0))
    return fail(SL_ERROR_INVALID_ARGUMENT, "duplicate_cost must be a finite number >= 0");
  if (!(std::isfinite(o.expected_rays) && o.expected_rays >= 0))
    return fail(SL_ERROR_INVALID_ARGUMENT, "expected_rays must be a finite number >= 0 (0 = any number)");
  if (sl::ray_box_given(o)) {
    for (int k = 0; k < 3; ++k)
      if (!(std::isfinite(o.ray_box_min[k]) && std::isfinite(o.ray_box_max[k])))
        return fail(SL_ERROR_INVALID_ARGUMENT, "ray_box_min and ray_box_max must be finite (or min > max for none)");
  } else {
    for (int k = 0; k < 3; ++k)
      if (std::isnan(o.ray_box_min[k]) || std::isnan(o.ray_box_max[k]))
        return fail(SL_ERROR_INVALID_ARGUMENT, "ray_box_min and ray_box_max must not be NaN");
  }
  return SL_OK;
}

SlStatus check_rays(const SlTree* tree, int64_t ray_count, const float* origins, const float* directions,
                    const float* tmin, int64_t tmin_stride, const float* tmax, int64_t tmax_stride, int32_t algorithm,
                    int32_t threads) {
  if (!tree) return fail(SL_ERROR_INVALID_ARGUMENT, "tree is NULL");
  if (ray_count < 0) return fail(SL_ERROR_INVALID_ARGUMENT, "ray_count must be >= 0");
  if (ray_count > 0 && (!origins || !directions || !tmin || !tmax))
    return fail(SL_ERROR_INVALID_ARGUMENT, "origins, directions, tmin and tmax must not be NULL");
  if ((tmin_stride != 0 && tmin_stride != 1) || (tmax_stride != 0 && tmax_stride != 1))
    return fail(SL_ERROR_INVALID_ARGUMENT, "tmin_stride and tmax_stride must be 0 (shared) or 1 (per ray)");
  if (algorithm != SL_ALGORITHM_TA_B && algorithm != SL_ALGORITHM_TA_A && algorithm != SL_ALGORITHM_TA_B_SINGLE)
    return fail(SL_ERROR_INVALID_ARGUMENT,
                "algorithm must be SL_ALGORITHM_TA_B (0), SL_ALGORITHM_TA_A (1) or SL_ALGORITHM_TA_B_SINGLE (2)");
  if (threads < 0) return fail(SL_ERROR_INVALID_ARGUMENT, "threads must be >= 0 (0 = all cores)");
  return SL_OK;
}

}  // namespace

struct SlTree {
  sl::Tree tree;
};

extern "C" {

int32_t sl_abi_version(void) { return SL_ABI_VERSION; }

const char* sl_version_string(void) { return "sightline_kd 0.1.0"; }

const char* sl_last_error(void) { return g_last_error.c_str(); }

int32_t sl_packet_lanes(void) { return sl::packet_lanes(); }

void sl_build_options_default(SlBuildOptions* o) {
  if (!o) return;
  o->traversal_cost = 1.0f;
  // A triangle test costs less than an inner-node step, whose left-or-right branch the CPU
  // mispredicts about every other time: 0.4 traced 1.01x and 1.03x as fast as 0.75 on the
  // geomean of 22 bench scenes in two interleaved runs (at worst 3 % slower, up to 1.18x
  // faster on gears-104k), in up to half the bytes, and builds up to 45 % faster
  // (`make bench-settings`, bench/README.md).
  o->intersection_cost = 0.4f;
  // Entering a leaf (its list, the loop, the stop test, the stack pop and the walk's restart)
  // costs about an inner-node step. Priced in, the SAH no longer splits where both children
  // would be visited by nearly every ray through the parent: 1.024x on the geomean of the 96
  // bench sets in-process (0.95x to 1.14x, 73 at 1.0 or more), 1 to 3 bytes per triangle
  // fewer (bench/README.md, "A leaf's own cost").
  o->leaf_cost = 1.0f;
  o->empty_bonus = 0.5f;
  o->max_leaf_size = 1;
  o->max_depth = 0;
  o->perfect_splits = 1;
  o->threads = 0;
  o->expected_rays = 0.0;
  o->precise_t = 1;
  // The float edge test: exact edges take 1.05x to 1.4x the time by scene (at da45fe5), camera
  // rays in packets up to 1.6x (the bench's "The edge test's precision", at 37e83b7), and changed 2 of
  // 3.0M answers on the bench's sets (bench/README.md, "Exact edges").
  o->exact_edges = 0;
  // A split in a node of up to 32 triangles prices each triangle it lists in both children
  // (build.cpp): gears-104k, whose long thin triangles sat in 7.0 leaves each, went from 64.5
  // to 36.6 bytes per triangle and built 2.2x as fast; one-core builds 1.10x to 1.22x as fast
  // elsewhere. Ray speed in-process on 60 bench sets: gears-104k 1.05x to 1.11x, grass 0.92x
  // to 1.05x, the geomean 1.00x to 1.01x (bench/README.md, "A duplicate's cost").
  o->duplicate_cost = 0.2f;
  for (int k = 0; k < 3; ++k) {
    o->ray_box_min[k] = INFINITY;  // an empty box: rays go anywhere
    o->ray_box_max[k] = -INFINITY;
  }
}

SlStatus sl_tree_build(const float* vertices, int64_t vertex_count, const int32_t* triangles, int64_t triangle_count,
                       const SlBuildOptions* options, SlProgress* progress, SlTree** out_tree) {
  if (!out_tree) return fail(SL_ERROR_INVALID_ARGUMENT, "out_tree is NULL");
  *out_tree = nullptr;
  if (vertex_count < 0 || triangle_count < 0)
    return fail(SL_ERROR_INVALID_ARGUMENT, "vertex_count and triangle_count must be >= 0");
  if ((vertex_count > 0 && !vertices) || (triangle_count > 0 && !triangles))
    return fail(SL_ERROR_INVALID_ARGUMENT, "vertices or triangles is NULL");
  if (vertex_count > INT32_MAX) return fail(SL_ERROR_INVALID_ARGUMENT, "more than 2^31 - 1 vertices");
  if (triangle_count >= (int64_t(1) << 30)) return fail(SL_ERROR_INVALID_ARGUMENT, "more than 2^30 - 1 triangles");
  SlBuildOptions opt;
  sl_build_options_default(&opt);
  if (options) opt = *options;
  if (SlStatus s = check_options(opt)) return s;
  for (int64_t i = 0; i < 3 * triangle_count; ++i) {
    if (triangles[i] < 0 || triangles[i] >= vertex_count)
      return fail(SL_ERROR_INVALID_ARGUMENT, "triangle " + std::to_string(i / 3) + " has vertex index " +
                                                 std::to_string(triangles[i]) + " outside [0, " +
                                                 std::to_string(vertex_count) + ")");
  }
  return guarded("sl_tree_build", [&] {
    SlTree* handle = new SlTree();
    try {
      sl::Tree& t = handle->tree;
      t.options = opt;
      if (opt.threads == 0) t.options.threads = resolve_threads(0);
      sl::set_geometry(t, vertices, vertex_count, triangles, triangle_count);
      sl::build_tree(t, progress);
      t.options.threads = opt.threads;
    } catch (...) {
      delete handle;
      throw;
    }
    *out_tree = handle;
    return SL_OK;
  });
}

void sl_tree_release(SlTree* tree) { delete tree; }

SlStatus sl_tree_stats(const SlTree* tree, SlTreeStats* out_stats) {
  if (!tree || !out_stats) return fail(SL_ERROR_INVALID_ARGUMENT, "tree or out_stats is NULL");
  *out_stats = tree->tree.stats;
  return SL_OK;
}

SlStatus sl_intersect(const SlTree* tree, int64_t ray_count, const float* origins, const float* directions,
                      const float* tmin, int64_t tmin_stride, const float* tmax, int64_t tmax_stride, int32_t algorithm,
                      int32_t threads, float* out_t, int32_t* out_prim, float* out_u, float* out_v,
                      SlProgress* progress) {
  if (SlStatus s = check_rays(tree, ray_count, origins, directions, tmin, tmin_stride, tmax, tmax_stride, algorithm,
                              threads))
    return s;
  if (ray_count > 0 && (!out_t || !out_prim)) return fail(SL_ERROR_INVALID_ARGUMENT, "out_t and out_prim must not be NULL");
  return guarded("sl_intersect", [&] {
    sl::RayBatch batch{ray_count, origins, directions, tmin, tmin_stride, tmax, tmax_stride, algorithm};
    sl::HitOutputs out{out_t, out_prim, out_u, out_v};
    if (!sl::run_intersect(tree->tree, batch, out, resolve_threads(threads), progress))
      return fail(SL_ERROR_CANCELLED, "sl_intersect: cancelled");
    return SL_OK;
  });
}

SlStatus sl_occluded(const SlTree* tree, int64_t ray_count, const float* origins, const float* directions,
                     const float* tmin, int64_t tmin_stride, const float* tmax, int64_t tmax_stride, int32_t algorithm,
                     int32_t threads, uint8_t* out_occluded, SlProgress* progress) {
  if (SlStatus s = check_rays(tree, ray_count, origins, directions, tmin, tmin_stride, tmax, tmax_stride, algorithm,
                              threads))
    return s;
  if (ray_count > 0 && !out_occluded) return fail(SL_ERROR_INVALID_ARGUMENT, "out_occluded must not be NULL");
  return guarded("sl_occluded", [&] {
    sl::RayBatch batch{ray_count, origins, directions, tmin, tmin_stride, tmax, tmax_stride, algorithm};
    if (!sl::run_occluded(tree->tree, batch, out_occluded, resolve_threads(threads), progress))
      return fail(SL_ERROR_CANCELLED, "sl_occluded: cancelled");
    return SL_OK;
  });
}

SlStatus sl_ray_order(const SlTree* tree, int64_t ray_count, const float* origins, const float* directions,
                      int32_t threads, int64_t* out_order) {
  if (!tree) return fail(SL_ERROR_INVALID_ARGUMENT, "tree is NULL");
  if (ray_count < 0) return fail(SL_ERROR_INVALID_ARGUMENT, "ray_count must be >= 0");
  if (ray_count > 0 && (!origins || !directions || !out_order))
    return fail(SL_ERROR_INVALID_ARGUMENT, "origins, directions and out_order must not be NULL");
  if (threads < 0) return fail(SL_ERROR_INVALID_ARGUMENT, "threads must be >= 0 (0 = all cores)");
  return guarded("sl_ray_order", [&] {
    const sl::RayBatch batch{ray_count, origins, directions, nullptr, 0, nullptr, 0, SL_ALGORITHM_TA_B};
    const std::vector<uint32_t> order = sl::trace_order(tree->tree, batch, resolve_threads(threads)).positions;
    for (int64_t i = 0; i < ray_count; ++i) out_order[i] = order.empty() ? i : int64_t(order[size_t(i)]);
    return SL_OK;
  });
}

}  // extern "C"
