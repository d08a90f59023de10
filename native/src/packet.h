// SPDX-License-Identifier: GPL-3.0-or-later
// TA_B for packets of coherent rays: camera rays, shadow rays from neighbouring receivers.
// Four lanes (SSE), or eight (AVX2, where the CPU has it: lanes.h); the code is the same.
//
// The rays walk the tree together, but each lane keeps its own TA_B state: exactly the
// values the single-ray walk (traverse.h) computes for that ray, its entry and exit points
// with their rounding boxes and its crossing points, made by the same float operations. At an
// inner node each lane is left only, right only or both, decided as in the single-ray walk;
// the packet goes into a child when some lane needs it, and a lane mask says which lanes are
// live in each subtree. So every lane visits exactly the leaves its own walk would, in the same
// order, over the same segments, and its answer is the same bit for bit. What the packet
// shares is the node fetches and decisions, and a triangle's first rejection test, done for
// all lanes at once. A subtree that only one lane enters is left to that lane's single-ray
// walk, started from the lane's own entry and exit points (walk_lane_alone).
//
// Rays form a packet only if they agree on the near child at every node and on the triangle
// test's shear axes: no direction component is zero (a ray lying in a plane needs the
// single-ray walk's nested walk), every axis has one sign in all lanes, and the dominant axis
// is the same. Their origins and directions must also lie close together, or they would share
// little.
#pragma once
#include <cmath>
#include <cstdint>
#include <type_traits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "lanes.h"
#include "traverse.h"

namespace sl {

template <class L>
struct RayPacket {
  using F = typename L::F;
  const Ray* ray;          // L::kWidth rays, each set up by setup_ray
  F o[3], d[3], inv_d[3];  // per axis, lane i from ray[i]
  F max_abs_o, max_abs_d;
  F ox, oy, oz, sx, sy;    // the origin in the shear's axes (kx, ky, kz) and the shear
  // For the lanes' end of the triangle test in double (closest_hits_of_lanes,
  // any_hits_of_lanes), lane i from ray i; read two at a time by pair_at.
  double t_unscale[L::kWidth], tmin_user[L::kWidth], tmax_user[L::kWidth];
  F tmin;
  int kx, ky, kz;
  bool left_first[3];      // d[k] > 0 in every lane: the left child is the near one
  bool fast_t;             // the rays' Ray::fast_t (one tree's option: the same in every lane)
  bool exact_edges;        // the rays' Ray::exact_edges (likewise)
};

// How far the lanes' directions may differ, as the slopes d[kx] / d[kz] and d[ky] / d[kz]
// (the shear, about 14 degrees at 0.25). Rays from one region heading every way (random rays
// sorted by origin, ray_order.h) would walk the union of their paths and lose to single rays:
// -9 % on balls-10k random; camera rays and shadow rays to one light differ far less.
constexpr float kPacketSlopeSpread = 0.25f;

// True when rays a and b (set up by setup_ray) could travel in one packet: make_packet's
// conditions for two lanes. One dominant axis (kx and ky follow from it and the sign of
// d[kz]), no zero direction component and one sign per axis, origins within `spread` of each
// other on every axis, and the slopes sx, sy within kPacketSlopeSpread. ray_order.cpp asks it
// of neighbours in a sample of a batch, to choose the batch's order.
inline bool could_share_packet(const Ray& a, const Ray& b, float spread) {
  if (a.kz != b.kz) return false;
  for (int k = 0; k < 3; ++k) {
    if (a.d[k] == 0.0f || b.d[k] == 0.0f || (a.d[k] > 0.0f) != (b.d[k] > 0.0f)) return false;
    if (!(std::fabs(a.o[k] - b.o[k]) <= spread)) return false;
  }
  return std::fabs(a.sx - b.sx) <= kPacketSlopeSpread && std::fabs(a.sy - b.sy) <= kPacketSlopeSpread;
}

// True when the rays at `rays` can travel as a packet (then fills p): could_share_packet for
// every lane against lane 0. `spread` bounds how far apart the origins may be, per axis.
// The lanes are filled first and then tested all at once: the tests lane by lane were 31
// instructions a ray and a branch each.
template <class L>
SL_LANES_INLINE bool make_packet(RayPacket<L>& p, const Ray* rays, float spread) {
  using F = typename L::F;
  constexpr int W = L::kWidth;
  const Ray* r = rays;
  for (int i = 1; i < W; ++i)
    if (r[i].kz != r[0].kz) return false;  // kx and ky follow from kz and the sign of d[kz]
  for (int i = 0; i < W; ++i) {  // lane i from ray i
    for (int k = 0; k < 3; ++k) {
      p.o[k][i] = r[i].o[k];
      p.d[k][i] = r[i].d[k];
      p.inv_d[k][i] = r[i].inv_d[k];
    }
    p.max_abs_o[i] = r[i].max_abs_o;
    p.max_abs_d[i] = r[i].max_abs_d;
    p.sx[i] = r[i].sx;
    p.sy[i] = r[i].sy;
    p.t_unscale[i] = r[i].t_unscale;
    p.tmin_user[i] = r[i].tmin_user;
    p.tmax_user[i] = r[i].tmax_user;
    p.tmin[i] = r[i].tmin;
  }
  const F zero{}, near = splat_lanes<F>(spread), similar = splat_lanes<F>(kPacketSlopeSpread);
  for (int k = 0; k < 3; ++k) {
    // No zero component and one sign per axis; origins within `spread` of lane 0's (NaN fails).
    const unsigned positive = L::mask(p.d[k] > zero);
    if (L::mask(p.d[k] == zero) || (positive != 0 && positive != L::kAll)) return false;
    if (L::mask(fabs_lanes(p.o[k] - splat_lanes<F>(r[0].o[k])) <= near) != L::kAll) return false;
    p.left_first[k] = positive == L::kAll;
  }
  if (L::mask((fabs_lanes(p.sx - splat_lanes<F>(r[0].sx)) <= similar) &
              (fabs_lanes(p.sy - splat_lanes<F>(r[0].sy)) <= similar)) != L::kAll)
    return false;
  p.ray = rays;
  p.kx = r[0].kx;
  p.ky = r[0].ky;
  p.kz = r[0].kz;
  p.ox = p.o[p.kx];
  p.oy = p.o[p.ky];
  p.oz = p.o[p.kz];
  p.fast_t = r[0].fast_t;
  p.exact_edges = r[0].exact_edges;
  return true;
}

// intersect_triangle's first rejection for every lane: bit i is clear only where lane i's
// edge functions have opposite signs, so intersect_triangle would return false at once. The
// lanes compute the scalar expressions, so a set bit is decided by intersect_triangle itself,
// and where some lane passes, `out` gets the values the rest of its test starts from.
template <bool kExact, class L>
SL_LANES_INLINE unsigned may_hit(const RayPacket<L>& p, const float* p0, const float* p1, const float* p2,
                                 LaneEdges<typename L::F>& out) {
  using F = typename L::F;
  const int kx = p.kx, ky = p.ky, kz = p.kz;
  auto at = [](float x) { return splat_lanes<F>(x); };
  const F ax[3] = {at(p0[kx]) - p.ox, at(p1[kx]) - p.ox, at(p2[kx]) - p.ox};
  const F ay[3] = {at(p0[ky]) - p.oy, at(p1[ky]) - p.oy, at(p2[ky]) - p.oy};
  const F az[3] = {at(p0[kz]) - p.oz, at(p1[kz]) - p.oz, at(p2[kz]) - p.oz};
  const EdgeFunctions<F> e(ax, ay, az, p.sx, p.sy);
  typename L::I unsure;  // exact edges: the lanes with an edge within its bound finish alone (lanes_to_finish)
  const unsigned pass = ~L::mask(e.template misses<kExact>(ax, ay, az, p.sx, p.sy, unsure)) & L::kAll;
  if (pass) set_lane_edges(out, e, ax, ay, az, unsure);
  return pass;
}

// A point of the packet walk: lane i is the single-ray walk's TabPoint for ray i.
template <class L>
struct PacketPoint {
  typename L::F lo[3], hi[3];  // per axis: the rounding box of each lane's position
  typename L::F t;
  uint32_t node;               // the far child to visit from here on; kNoNode ends the walk
  unsigned mask;               // the lanes live on the segment from here to `prev`
  int32_t prev;
};

// set_point for every lane (a packet has no zero direction component, so moving is 1).
template <class L>
SL_LANES_INLINE void set_point_lanes(PacketPoint<L>& p, const RayPacket<L>& r, const typename L::F& t) {
  using F = typename L::F;
  const F err = kPointError * (r.max_abs_o + fabs_lanes(t) * r.max_abs_d);
  for (int k = 0; k < 3; ++k) {
    const F pos = r.o[k] + t * r.d[k];
    p.lo[k] = pos - err;
    p.hi[k] = pos + err;
  }
  p.t = t;
}

// Lanes in `from_mask` take their values from `from` (near-only lanes keep their exit as the
// near segment's end, far-only lanes start the far segment at their entry).
template <class L>
SL_LANES_INLINE void take_lanes(PacketPoint<L>& p, const PacketPoint<L>& from, unsigned from_mask) {
  const typename L::I m = L::of(from_mask);
  for (int k = 0; k < 3; ++k) {
    p.lo[k] = select_lanes(m, from.lo[k], p.lo[k]);
    p.hi[k] = select_lanes(m, from.hi[k], p.hi[k]);
  }
  p.t = select_lanes(m, from.t, p.t);
}

// The live points are the entry and the exit chain, at most one per level: depth + 2.
constexpr int kPacketStackSize = 100 + 8;

// Of the lanes in `live`, those whose query says after a leaf that its answer is final
// (Query::finished(t_exit)). For closest hits one comparison over the lanes: the loop over a
// varying set of lanes was a branch the predictor lost about twice per camera ray.
// ClosestHit::finished is prim >= 0 && t <= t_exit, and t stays +inf until the lane has a
// hit (whose t is finite).
template <class L, class Query>
SL_LANES_INLINE unsigned finished_lanes(const Query* lane, const typename L::F& t_exit, unsigned live) {
  using F = typename L::F;
  if constexpr (std::is_same<Query, ClosestHit>::value) {
    F t;
    for (int i = 0; i < L::kWidth; ++i) t[i] = lane[i].t;
    return L::mask((t <= t_exit) & (t < splat_lanes<F>(kInf))) & live;
  } else {
    unsigned out = 0;
    for (unsigned m = live; m; m &= m - 1) {
      const int i = __builtin_ctz(m);
      if (lane[i].finished(t_exit[i])) out |= 1u << i;
    }
    return out;
  }
}

// Two doubles, SSE2's native width: wider double vectors are not native without AVX-512 (or
// AVX), and GCC compared their lanes one by one.
typedef double Double2 __attribute__((vector_size(16)));
typedef int64_t Long2 __attribute__((vector_size(16)));
typedef float Float2 __attribute__((vector_size(8)));

// Lanes 2c and 2c + 1 of x, as doubles.
template <class F>
SL_LANES_INLINE Double2 pair_as_double(const F& x, int c) {
  return __builtin_convertvector((Float2{x[2 * c], x[2 * c + 1]}), Double2);
}
// Lanes 2c and 2c + 1 of a per-lane array of doubles.
SL_LANES_INLINE Double2 pair_at(const double* x, int c) { return Double2{x[2 * c], x[2 * c + 1]}; }
SL_LANES_INLINE unsigned pair_mask(const Long2& x) {  // bit i set where lane i is true
#if defined(__SSE2__)
  return unsigned(_mm_movemask_pd(__m128d(x)));
#else
  return unsigned(x[0] & 1) | unsigned(x[1] & 1) << 1;
#endif
}

// The first steps of hit_after_edges for lanes `m` of a triangle, shared by the two queries'
// lane functions below: the mailbox (Query::consider's), then the lanes with an edge function
// of 0 (returned: they run hit_after_edges alone) and those whose det is 0 or not finite (no
// hit) are taken out of m. With exact edges, the lanes with an edge within its bound and those
// whose det is 0 or not finite run hit_after_edges alone (exact_edge_values decides them).
template <bool kExact, class L, class Query>
SL_LANES_INLINE unsigned lanes_to_finish(Query* lane, int32_t id, const LaneEdges<typename L::F>& e, unsigned& m) {
  using F = typename L::F;
  for (unsigned left = m; left; left &= left - 1) {
    const int i = __builtin_ctz(left);
    if (lane[i].recent.seen(id)) m &= ~(1u << i);
  }
  if (!m) return 0;
  const F zero{};
  unsigned alone = m & L::mask((e.U == zero) | (e.V == zero) | (e.W == zero));
  const F det = e.U + e.V + e.W;
  const unsigned usable = L::mask((det != zero) & (fabs_lanes(det) < splat_lanes<F>(kInf)));
  if constexpr (kExact) alone |= m & (L::mask(e.unsure) | ~usable);
  m &= ~alone & usable;
  return alone;
}

// Each lane's corner nearest its origin (the base of the plane's t), as hit_after_edges picks it
// from the corners' sizes; x, y, z in base[0..2].
template <class L>
SL_LANES_INLINE void nearest_corners(const LaneEdges<typename L::F>& e, const float* p0, const float* p1,
                                     const float* p2, typename L::F* base) {
  using F = typename L::F;
  const F s0 = e.size[0], s1 = e.size[1], s2 = e.size[2];
  const typename L::I a = s0 <= s1, first = a & (s0 <= s2), second = ~a & (s1 <= s2);
  for (int k = 0; k < 3; ++k)
    base[k] = select_lanes(first, splat_lanes<F>(p0[k]), select_lanes(second, splat_lanes<F>(p1[k]), splat_lanes<F>(p2[k])));
}

// fast_t_hit for the lanes `m` (a tree with precise_t = 0): the same float operations in the
// same order lane by lane, so each lane's t is the single ray's bit for bit. Returns the lanes
// whose t lies in [tmin, tmax] and in the caller's bounds, their t in `t`.
template <class L>
SL_LANES_INLINE unsigned fast_t_lanes(const RayPacket<L>& p, const float* p0, const float* p1, const float* p2,
                                      const LaneEdges<typename L::F>& e, const FloatPlane& fp,
                                      const typename L::F& tmax, unsigned m, typename L::F& t) {
  using F = typename L::F;
  F tb[3];
  nearest_corners<L>(e, p0, p1, p2, tb);
  for (int k = 0; k < 3; ++k) tb[k] -= p.o[k];
  const F n0 = splat_lanes<F>(fp.n[0]), n1 = splat_lanes<F>(fp.n[1]), n2 = splat_lanes<F>(fp.n[2]);
  const F num = (n0 * tb[0] + n1 * tb[1]) + n2 * tb[2];
  const F den = (n0 * p.d[0] + n1 * p.d[1]) + n2 * p.d[2];
  t = num / den;
  const typename L::I finite = fabs_lanes(t) < splat_lanes<F>(kInf);
  if ((L::mask(finite) & m) != m) {  // the paper's t where the plane's is not finite
    const int kz = p.kz;
    const F sz = p.inv_d[kz];
    const F Az = sz * (splat_lanes<F>(p0[kz]) - p.oz), Bz = sz * (splat_lanes<F>(p1[kz]) - p.oz),
            Cz = sz * (splat_lanes<F>(p2[kz]) - p.oz);
    t = select_lanes(finite, t, (e.U * Az + e.V * Bz + e.W * Cz) / (e.U + e.V + e.W));
  }
  m &= L::mask((t >= p.tmin) & (t <= tmax) & (t <= splat_lanes<F>(0x1p66f)));
  for (unsigned left = m; left; left &= left - 1) {  // the caller's bounds, in double
    const int i = __builtin_ctz(left);
    const double t_user = double(t[i]) * p.t_unscale[i];
    if (!(t_user >= p.tmin_user[i] && t_user <= p.tmax_user[i])) m &= ~(1u << i);
  }
  return m;
}

// The rest of the closest-hit test (hit_after_edges<true>) for the lanes `m` of a packet that
// passed one triangle's edge test, two lanes at a time in double: the same float and double
// operations lane by lane, in the same order (the library is built with -ffp-contract=off), so
// every lane gets hit_after_edges' answer bit for bit; then ClosestHit::take as consider()
// would. A lane that needs one of hit_after_edges' rare paths (an edge function of 0, the
// plane's careful terms, a plane parallel in double) runs hit_after_edges itself. Lane by lane,
// each call cost about 155 instructions on camera rays, three to four lanes a triangle.
template <bool kExact, class L>
SL_LANES_INLINE void closest_hits_of_lanes(ClosestHit* lane, const RayPacket<L>& p, int32_t id, const float* p0,
                                           const float* p1, const float* p2, const LaneEdges<typename L::F>& e,
                                           unsigned m, LazyPlane& shared) {
  using F = typename L::F;
  constexpr int W = L::kWidth;
  unsigned one_by_one = lanes_to_finish<kExact, L>(lane, id, e, m);
  const F det = e.U + e.V + e.W;
  F tmax;
  for (int i = 0; i < W; ++i) tmax[i] = lane[i].limit;
  unsigned hit = 0;  // lanes whose hit stands, at t_of (user units t_user_of)
  double t_of[W], t_user_of[W];
  if (m && p.fast_t) {
    F t;
    hit = fast_t_lanes<L>(p, p0, p1, p2, e, shared.get_float(), tmax, m, t);
    for (unsigned left = hit; left; left &= left - 1) {
      const int i = __builtin_ctz(left);
      t_of[i] = t[i];
      t_user_of[i] = double(t[i]) * p.t_unscale[i];
    }
  } else if (m) {
    F base[3];
    nearest_corners<L>(e, p0, p1, p2, base);
    const TrianglePlane& pl = shared.get();
    for (int c = 0; c < W / 2; ++c) {
      const unsigned pair = (m >> (2 * c)) & 3u;
      if (!pair) continue;
      Double2 tb[3], d[3];
      for (int k = 0; k < 3; ++k) {
        tb[k] = pair_as_double(base[k], c) - pair_as_double(p.o[k], c);
        d[k] = pair_as_double(p.d[k], c);
      }
      const PlaneTerms<Double2> terms(pl, tb, d, pair_as_double(p.max_abs_d, c));
      const Double2 t = terms.num / terms.den;
      // The careful terms, or a t that is not finite (a plane parallel in double, or one met
      // beyond double's range, where hit_after_edges falls back to the paper's t).
      const double inf = kInf;
      const unsigned rare = pair & pair_mask(terms.needs_care() | ~((t < inf) & (t > -inf)));
      one_by_one |= rare << (2 * c);
      const Double2 t_user = t * pair_at(p.t_unscale, c);
      const unsigned in = pair & ~rare &
                          pair_mask((t >= pair_as_double(p.tmin, c)) & (t <= pair_as_double(tmax, c)) &
                                    (t <= 0x1p66) & (t_user >= pair_at(p.tmin_user, c)) &
                                    (t_user <= pair_at(p.tmax_user, c)));
      hit |= in << (2 * c);
      std::memcpy(t_of + 2 * c, &t, sizeof t);
      std::memcpy(t_user_of + 2 * c, &t_user, sizeof t_user);
    }
  }
  if (hit) {
    const F u = e.V / det, v = e.W / det;
    for (; hit; hit &= hit - 1) {
      const int i = __builtin_ctz(hit);
      TriangleHit h;
      h.t = float(t_of[i]);
      h.t_user = float(t_user_of[i]);
      h.u = u[i];
      h.v = v[i];
      lane[i].take(id, h);
    }
  }
  for (; one_by_one; one_by_one &= one_by_one - 1) {
    const int i = __builtin_ctz(one_by_one);
    TriangleHit h;
    if (hit_after_edges<true>(p.ray[i], p0, p1, p2, e.lane(i), p.tmin[i], tmax[i], h, &shared)) lane[i].take(id, h);
  }
}

// The rest of the any-hit test (hit_after_edges<false>) for the lanes `m` that passed one
// triangle's edge test, all lanes at once where quick_t_verdict's bound decides: the same bound
// (plane_error_bound) on the same float plane, each dot product's terms summed in the same
// order, and the comparisons that need the caller's bounds (TBounds) in double, two lanes at a
// time. A lane the bound leaves unsure, or with an edge function of 0, runs hit_after_edges
// itself, which decides as before. Returns the lanes that hit. Lane by lane, each call cost
// about 140 instructions on shadow rays, 2.8 lanes a triangle.
template <bool kExact, class L>
SL_LANES_INLINE unsigned any_hits_of_lanes(AnyHit* lane, const RayPacket<L>& p, int32_t id, const float* p0,
                                           const float* p1, const float* p2, const LaneEdges<typename L::F>& e,
                                           unsigned m, LazyPlane& shared) {
  using F = typename L::F;
  constexpr int W = L::kWidth;
  unsigned one_by_one = lanes_to_finish<kExact, L>(lane, id, e, m);
  const F zero{};
  unsigned hit = 0;
  if (m && p.fast_t) {
    F tmax, t;
    for (int i = 0; i < W; ++i) tmax[i] = p.ray[i].tmax;
    hit = fast_t_lanes<L>(p, p0, p1, p2, e, shared.get_float(), tmax, m, t);
  } else if (m) {
    const FloatPlane& fp = shared.get_float();
    const F n0 = splat_lanes<F>(fp.n[0]), n1 = splat_lanes<F>(fp.n[1]), n2 = splat_lanes<F>(fp.n[2]);
    const F m0 = splat_lanes<F>(fp.m[0]), m1 = splat_lanes<F>(fp.m[1]), m2 = splat_lanes<F>(fp.m[2]);
    F tb[3];
    nearest_corners<L>(e, p0, p1, p2, tb);
    for (int k = 0; k < 3; ++k) tb[k] -= p.o[k];
    const F num = (n0 * tb[0] + n1 * tb[1]) + n2 * tb[2];
    const F den = (n0 * p.d[0] + n1 * p.d[1]) + n2 * p.d[2];
    const F base_size = min_lanes(min_lanes(e.size[0], e.size[1]), e.size[2]);
    const F en = plane_error_bound((m0 * fabs_lanes(tb[0]) + m1 * fabs_lanes(tb[1])) + m2 * fabs_lanes(tb[2]), base_size);
    const F ed = plane_error_bound((m0 * fabs_lanes(p.d[0]) + m1 * fabs_lanes(p.d[1])) + m2 * fabs_lanes(p.d[2]), p.max_abs_d);
    const F an = fabs_lanes(num), ad = fabs_lanes(den);
    const unsigned sure = m & L::mask((an > en) & (ad > ed));
    const unsigned same_sign = L::mask((num > zero) == (den > zero));
    // t < 0 for sure: outside where tmin >= 0 (as quick_t_verdict), else left to the lane.
    unsigned outside = sure & ~same_sign & L::mask(p.tmin >= zero);
    const unsigned ahead = sure & same_sign;
    for (int c = 0; c < W / 2; ++c) {
      const unsigned pair = (ahead >> (2 * c)) & 3u;
      if (!pair) continue;
      const TBounds<Double2> b(pair_as_double(an, c), pair_as_double(en, c), pair_as_double(ad, c), pair_as_double(ed, c));
      const Double2 tmax{p.ray[2 * c].tmax, p.ray[2 * c + 1].tmax};
      const Double2 t_unscale = pair_at(p.t_unscale, c), tmin_user = pair_at(p.tmin_user, c),
                    tmax_user = pair_at(p.tmax_user, c);
      const unsigned beyond = pair & pair_mask(b.beyond(tmax));
      const unsigned inside = pair & ~beyond & pair_mask(b.inside(tmax, t_unscale, tmin_user, tmax_user));
      outside |= beyond << (2 * c);
      hit |= inside << (2 * c);
    }
    one_by_one |= m & ~hit & ~outside;  // unsure: the lane's own test decides
  }
  for (unsigned h = hit; h; h &= h - 1) lane[__builtin_ctz(h)].hit = true;
  for (; one_by_one; one_by_one &= one_by_one - 1) {
    const int i = __builtin_ctz(one_by_one);
    TriangleHit h;
    lane[i].hit = hit_after_edges<false>(p.ray[i], p0, p1, p2, e.lane(i), p.tmin[i], p.ray[i].tmax, h, &shared);
    if (lane[i].hit) hit |= 1u << i;
  }
  return hit;
}

// A single-ray query (ClosestHit, AnyHit) per lane. Query::test(tree, ray, id) returns true
// when the lane is answered at once; Query::finished(t_exit) after a leaf.
template <class Query, class L>
struct PacketQuery {
  Query lane[L::kWidth];
  unsigned done = 0;  // lanes whose answer is final

  // The ray's exact_edges as a template argument, as TriangleTests::test_leaf has it.
  SL_LANES_INLINE void leaf(const Tree& tree, const RayPacket<L>& p, const KdNode& node, unsigned mask,
                            const typename L::F& t_exit) {
    if (p.exact_edges)
      leaf_as<true>(tree, p, node, mask, t_exit);
    else
      leaf_as<false>(tree, p, node, mask, t_exit);
  }
  template <bool kExact>
  SL_LANES_INLINE void leaf_as(const Tree& tree, const RayPacket<L>& p, const KdNode& node, unsigned mask,
                               const typename L::F& t_exit) {
    const LeafList list = tree.leaf_list(node);
    for (uint32_t j = 0; j < list.count; ++j) {
      const int32_t id = int32_t(list.ids[j]);
      unsigned m = mask & ~done;
      if (!m) return;
      const float *p0 = tree.vertex(id, 0), *p1 = tree.vertex(id, 1), *p2 = tree.vertex(id, 2);
      LaneEdges<typename L::F> edges;
      m &= may_hit<kExact>(p, p0, p1, p2, edges);
      if (!m) continue;
      LazyPlane plane(p0, p1, p2);  // made once for the lanes that need it
      if (m & (m - 1)) {  // two lanes or more at once; one goes on alone, which costs less
        if constexpr (std::is_same<Query, ClosestHit>::value) {
          closest_hits_of_lanes<kExact, L>(lane, p, id, p0, p1, p2, edges, m, plane);
          continue;
        } else if constexpr (std::is_same<Query, AnyHit>::value) {
          done |= any_hits_of_lanes<kExact, L>(lane, p, id, p0, p1, p2, edges, m, plane);
          continue;
        }
      }
      for (; m; m &= m - 1) {
        const int i = __builtin_ctz(m);
        if (lane[i].test(tree, p.ray[i], id, edges.lane(i), &plane)) done |= 1u << i;
      }
    }
    done |= finished_lanes<L>(lane, t_exit, mask & ~done);
  }
};

// Lane i of a packet's point as the single-ray walk has it (the same values).
template <class L>
SL_LANES_INLINE void lane_point(TabPoint& to, const PacketPoint<L>& from, int i) {
  to.lo = Float4{from.lo[0][i], from.lo[1][i], from.lo[2][i], 0.0f};
  to.hi = Float4{from.hi[0][i], from.hi[1][i], from.hi[2][i], 0.0f};
  to.t = from.t[i];
}

// Subtree `start` for the one lane i that a packet has left in it, by the single-ray walk
// over the lane's segment entry -> exit: the leaves, order and values its lane would get in
// the packet walk, without the packet's work for its other lanes. True when the lane's
// answer is final. Out of line: it is the whole single-ray walk, and it is not the common path.
template <class Query, class L>
__attribute__((noinline)) bool walk_lane_alone(const Tree& tree, const Ray& r, Query& q, uint32_t start,
                                               const PacketPoint<L>& entry, const PacketPoint<L>& exit, int i) {
  TabPoint stack[kTabStackSize];
  lane_point(stack[0], entry, i);
  lane_point(stack[1], exit, i);
  stack[0].node = kNoNode;
  stack[0].prev = -1;
  return ta_b_walk(tree, r, q, start, stack, 0);
}

template <class Query, class L>
SL_LANES_INLINE void traverse_ta_b_packet(const Tree& tree, const RayPacket<L>& p, PacketQuery<Query, L>& q) {
  using F = typename L::F;
  constexpr int W = L::kWidth;
  if (tree.nodes.empty()) return;
  F t0{}, t1{};
  unsigned live = 0;
  for (int i = 0; i < W; ++i) {
    float a = 0.0f, b = 0.0f;
    if (clip_to_box(p.ray[i], tree.bounds4, a, b)) live |= 1u << i;
    t0[i] = a;
    t1[i] = b;
  }
  q.done = L::kAll & ~live;
  if (!live) return;
  PacketPoint<L> stack[kPacketStackSize];
  set_point_lanes(stack[0], p, t0);
  set_point_lanes(stack[1], p, t1);
  stack[0].node = stack[1].node = kNoNode;
  stack[0].prev = stack[1].prev = -1;
  stack[0].mask = stack[1].mask = 0;

  const KdNode* nodes = tree.nodes.data();
  int en = 0, ex = 1;
  unsigned mask = live;
  const KdNode* node = nodes + Tree::kRoot;
  // A subtree that only one lane enters goes on by that lane's own walk (walk_lane_alone):
  // on the shadow sets whose packets split up most, a packet step for one lane cost more than
  // the single-ray step. In-process A/B over 45 camera and shadow sets: +3.8 % (geomean),
  // up to +13 % (bench/README.md, "One lane left").
  for (;;) {
    while ((mask & (mask - 1)) && !node->is_leaf()) {
      const int k = node->axis();
      const F s = splat_lanes<F>(node->split);
      const PacketPoint<L>& E = stack[en];
      const PacketPoint<L>& X = stack[ex];
      // The single-ray tests, lane by lane: both ends left of the plane, or both right.
      const unsigned left_only = L::mask((X.hi[k] < s) & (E.hi[k] < s)) & mask;
      const unsigned right_only = L::mask(~(X.hi[k] < s) & (X.lo[k] > s) & (E.lo[k] > s)) & mask;
      const unsigned need_left = mask & ~right_only, need_right = mask & ~left_only;
      if (!need_right) {
        node = node->below(nodes);
        continue;
      }
      if (!need_left) {
        node = node->above(nodes);
        continue;
      }
      const bool left_first = p.left_first[k];
      const uint32_t left = uint32_t(node->below(nodes) - nodes), right = uint32_t(node->above(nodes) - nodes);
      const unsigned near_mask = left_first ? need_left : need_right;
      const unsigned far_mask = left_first ? need_right : need_left;
      F t = (s - p.o[k]) * p.inv_d[k];
      t = select_lanes(t >= E.t, t, E.t);
      t = select_lanes(t <= X.t, t, X.t);
      const int prev_exit = ex;
      ++ex;
      if (ex == en) ++ex;
      PacketPoint<L>& c = stack[ex];
      set_point_lanes(c, p, t);
      c.lo[k] = c.hi[k] = s;  // exact: the crossing lies in the plane
      if (const unsigned near_only = near_mask & ~far_mask) take_lanes(c, X, near_only);
      if (const unsigned far_only = far_mask & ~near_mask) take_lanes(c, E, far_only);
      c.node = left_first ? right : left;
      c.mask = far_mask;
      c.prev = prev_exit;
      mask = near_mask;
      node = nodes + (left_first ? left : right);
    }
    if (mask & (mask - 1)) {
      q.leaf(tree, p, *node, mask, stack[ex].t);
    } else {  // one lane (mask is never empty here)
      const int i = __builtin_ctz(mask);
      if (walk_lane_alone(tree, p.ray[i], q.lane[i], uint32_t(node - nodes), stack[en], stack[ex], i)) q.done |= mask;
    }
    // On to the next far subtree that still has a live lane.
    do {
      if (q.done == L::kAll) return;
      en = ex;
      if (stack[en].node == kNoNode) return;
      node = nodes + stack[en].node;
      mask = stack[en].mask & ~q.done;
      ex = stack[en].prev;
    } while (!mask);
  }
}

}  // namespace sl
