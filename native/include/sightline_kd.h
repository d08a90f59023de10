/* SPDX-License-Identifier: GPL-3.0-or-later
 *
 * sightline_kd: a SAH kd-tree for ray queries, behind a plain C ABI.
 *
 * Conventions (modelled on Embree's C API):
 *  - Trees are opaque handles made by sl_tree_build and freed by sl_tree_release.
 *  - Every call that can fail returns an SlStatus; on failure sl_last_error() gives a
 *    message for the calling thread. No C++ exception, abort or assert crosses this ABI.
 *  - A built tree is immutable: any number of threads may query one tree at once.
 *  - Arrays are C-contiguous. Vertices are float32 (n,3), triangles int32 (m,3), rays
 *    float32 (n,3). Directions need not be unit length; t is in units of the direction.
 *  - A hit counts when tmin <= t <= tmax. Rays with a zero or NaN direction, or with
 *    tmin > tmax, miss. Degenerate triangles (zero area, NaN or Inf vertex) are never hit.
 */
#ifndef SIGHTLINE_KD_H
#define SIGHTLINE_KD_H

#include <stdint.h>

#if defined(_WIN32)
#  define SL_API __declspec(dllexport)
#else
#  define SL_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

#define SL_ABI_VERSION 6

typedef enum SlStatus {
  SL_OK = 0,
  SL_ERROR_INVALID_ARGUMENT = 1,
  SL_ERROR_OUT_OF_MEMORY = 2,
  SL_ERROR_CANCELLED = 3,
  SL_ERROR_INTERNAL = 4
} SlStatus;

typedef enum SlAlgorithm {
  SL_ALGORITHM_TA_B = 0,        /* Havran's TA_B: exact on split planes (the default); groups
                                   of four coherent rays walk the tree as one packet */
  SL_ALGORITHM_TA_A = 1,        /* Jansen / Sung-Shirley / pbrt: the baseline */
  SL_ALGORITHM_TA_B_SINGLE = 2  /* TA_B one ray at a time: the same answers bit for bit as
                                   SL_ALGORITHM_TA_B, for measuring what packets give */
} SlAlgorithm;

typedef struct SlBuildOptions {
  float traversal_cost;    /* cost of one inner-node step */
  float intersection_cost; /* cost of one ray/triangle test */
  float leaf_cost;         /* cost of visiting a leaf with triangles, beyond their tests (>= 0) */
  float empty_bonus;       /* in [0,1): discount of a split that cuts off empty space */
  int32_t max_leaf_size;   /* a node this small or smaller becomes a leaf without a sweep */
  int32_t max_depth;       /* safety limit; 0 picks 8 + 1.3 log2(triangles) as pbrt does */
  int32_t perfect_splits;  /* 1: a straddling triangle's box in each child is that of its part
                              on the child's side of the plane; 0: its box cut to the voxel */
  int32_t threads;         /* build threads; 0 = all cores */
  double expected_rays;    /* rays the tree is built for; 0 = any number (the full SAH tree).
                              Given, a split must also save more ray work than it costs to
                              build, so a tree for few rays (a bake) stops earlier */
  /* A box holding every ray segment the tree will trace, or min > max (the default) for any
   * ray. Given, triangles that cannot meet the box (their bounds miss it, or their plane
   * passes by it) are left out of the tree. */
  float ray_box_min[3];
  float ray_box_max[3];
  /* 1 (the default): a hit's t from the triangle's plane in double, within about 2^-25 of the
   * true t, with a careful path for the hard cases (grazing rays, origins near the plane).
   * 0: t from the triangle's plane in float, as Embree computes it: faster where rays hit often,
   * t off by float rounding (worst for grazing rays and origins near the plane).
   * Hit or miss is the watertight edge test's in both. Like Embree's RTC_SCENE_FLAG_ROBUST, a
   * property of the tree that its queries use; the build is the same. */
  int32_t precise_t;
  /* Cost of each triangle that a split lists in both children (>= 0), in the same units as
   * the costs above, per ray through the node. The SAH prices such a triangle only by the
   * tests of the rays that enter each child; it does not see the larger tree (more nodes and
   * lists to read, a longer build). Charged in nodes of at most 32 triangles only, so it never
   * leaves more than 32 in a leaf the plain SAH would split. 0 is the plain SAH; the default
   * 0.2 keeps a scene of long thin triangles from listing each of them in many leaves. */
  float duplicate_cost;
  /* 1: hit or miss exactly as for the caller's ray and triangle in exact arithmetic. The
   * watertight edge test works on the ray sheared with rounded slopes, so a ray passing
   * within a fraction of a float ulp of an edge may be counted on the wrong side of it (a hit
   * on a triangle it passes by, or a miss of one it grazes, never a gap between two
   * triangles); with exact_edges each edge function within its rounding bound takes its exact
   * sign instead. 0 (the default): the float test, as Embree's robust mode, a little faster.
   * Like precise_t, a property of the tree that its queries use; the build is the same. */
  int32_t exact_edges;
} SlBuildOptions;

typedef struct SlTreeStats {
  int64_t triangles;            /* triangles given */
  int64_t degenerate_triangles; /* never hit: zero area, NaN or Inf */
  int64_t culled_triangles;     /* outside the reach of ray_box, left out */
  int64_t nodes;                /* inner + leaf */
  int64_t leaves;
  int64_t empty_leaves;
  int64_t max_depth;
  int64_t triangle_refs;        /* sum of leaf list lengths */
  int64_t bytes;                /* nodes + leaf lists + triangle data */
  double build_seconds;
  double sah_cost;              /* expected cost of a random ray, in units of traversal_cost */
  float bounds_min[3];
  float bounds_max[3];
} SlTreeStats;

/* Shared with the caller while a batch runs: `done` counts finished rays (read it from
 * another thread); set `cancel` to nonzero to stop early with SL_ERROR_CANCELLED. */
typedef struct SlProgress {
  int64_t done;
  int32_t cancel;
  int32_t reserved;
} SlProgress;

typedef struct SlTree SlTree;

SL_API int32_t sl_abi_version(void);
SL_API const char* sl_version_string(void);
SL_API const char* sl_last_error(void);
SL_API void sl_build_options_default(SlBuildOptions* options);
/* Rays per packet in TA_B's packet walk on this CPU: 8 where it has AVX2 (Linux and macOS
 * x86-64 builds), else 4; SIGHTLINE_PACKET_LANES=4 in the environment keeps 4. The answers are
 * the same bit for bit either way (and as SL_ALGORITHM_TA_B_SINGLE's). */
SL_API int32_t sl_packet_lanes(void);

SL_API SlStatus sl_tree_build(const float* vertices, int64_t vertex_count,
                              const int32_t* triangles, int64_t triangle_count,
                              const SlBuildOptions* options, SlProgress* progress,
                              SlTree** out_tree);
SL_API void sl_tree_release(SlTree* tree);
SL_API SlStatus sl_tree_stats(const SlTree* tree, SlTreeStats* out_stats);

/* tmin / tmax: one value per ray when the stride is 1, one shared value when it is 0.
 * Outputs may be NULL where not wanted (except t and prim for intersect).
 * threads: 0 = all cores. Results do not depend on the thread count. */
SL_API SlStatus sl_intersect(const SlTree* tree, int64_t ray_count,
                             const float* origins, const float* directions,
                             const float* tmin, int64_t tmin_stride,
                             const float* tmax, int64_t tmax_stride,
                             int32_t algorithm, int32_t threads,
                             float* out_t, int32_t* out_prim, float* out_u, float* out_v,
                             SlProgress* progress);

SL_API SlStatus sl_occluded(const SlTree* tree, int64_t ray_count,
                            const float* origins, const float* directions,
                            const float* tmin, int64_t tmin_stride,
                            const float* tmax, int64_t tmax_stride,
                            int32_t algorithm, int32_t threads,
                            uint8_t* out_occluded, SlProgress* progress);

/* The order sl_intersect and sl_occluded trace this batch in: out_order[i] (ray_count values)
 * is the batch position of the i-th ray traced; 0, 1, 2, ... where the batch keeps its order.
 * A batch whose neighbouring rays could not share a packet is traced in an order of its own
 * when sorting makes them coherent (rays from scattered surface points to one light); the
 * answers do not depend on the order. The order is made on up to `threads` threads (0 = all
 * cores), as sl_intersect and sl_occluded make it, and is the same for any number. For
 * measurement and tests. */
SL_API SlStatus sl_ray_order(const SlTree* tree, int64_t ray_count,
                             const float* origins, const float* directions,
                             int32_t threads, int64_t* out_order);

#ifdef __cplusplus
}
#endif
#endif /* SIGHTLINE_KD_H */
