// SPDX-License-Identifier: GPL-3.0-or-later
// Small vector and box types shared by the builder and the traversals.
#pragma once
#include <cmath>
#include <cstdint>
#include <limits>
#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace sl {

constexpr float kInf = std::numeric_limits<float>::infinity();

struct Vec3f {
  float v[3];
  float operator[](int i) const { return v[i]; }
  float& operator[](int i) { return v[i]; }
};

inline float min_f(float a, float b) { return b < a ? b : a; }
inline float max_f(float a, float b) { return b > a ? b : a; }

// Axis-aligned box; an empty box has lo > hi.
struct Box {
  float lo[3] = {kInf, kInf, kInf};
  float hi[3] = {-kInf, -kInf, -kInf};

  // Plain comparisons rather than std::fmin, which compiles to a libm call; inputs are finite.
  void extend(const float* p) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = p[k] < lo[k] ? p[k] : lo[k];
      hi[k] = p[k] > hi[k] ? p[k] : hi[k];
    }
  }
  bool empty() const { return !(lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2]); }
  // Cut to `voxel` (empty where the two do not meet).
  void clip_to(const Box& voxel) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = max_f(lo[k], voxel.lo[k]);
      hi[k] = min_f(hi[k], voxel.hi[k]);
    }
  }
  // Computed in double: coordinates up to FLT_MAX must not overflow the cost model.
  double surface_area() const {
    if (empty()) return 0.0;
    double dx = double(hi[0]) - lo[0], dy = double(hi[1]) - lo[1], dz = double(hi[2]) - lo[2];
    return 2.0 * (dx * dy + dy * dz + dz * dx);
  }
};

// Four floats as one SSE register (GCC/Clang vector extension: plain IEEE operations lane by
// lane, the same roundings as scalar code; lane 3 is unused padding).
typedef float Float4 __attribute__((vector_size(16)));
typedef int32_t Int4 __attribute__((vector_size(16)));  // a lane comparison: -1 true, 0 false

// Always inlined: the packets' eight-lane instances are compiled only inside AVX2 functions
// (lanes.h), never as calls.
#define SL_LANES_INLINE __attribute__((always_inline)) inline

// Lane by lane helpers for any of these vector types (Float4 here, lanes.h's Float8).
// A loop for eight lanes and an initializer list for four: each the cheaper form, by
// callgrind (the list cost 5 % more instructions per camera ray in eight-lane packets, the
// loop 9 more per ray in the four-lane ray set-up).
template <class F>
SL_LANES_INLINE F splat_lanes(float x) {
  F v;
  for (unsigned i = 0; i < sizeof(F) / sizeof(float); ++i) v[i] = x;
  return v;
}
template <>
SL_LANES_INLINE Float4 splat_lanes<Float4>(float x) {
  return Float4{x, x, x, x};
}
inline Float4 splat(float x) { return splat_lanes<Float4>(x); }
template <class F, class I>
SL_LANES_INLINE F select_lanes(const I& mask, const F& if_true, const F& if_false) {
  return F((I(if_true) & mask) | (I(if_false) & ~mask));
}
// min_f / max_f above (b < a ? b : a), with the same answer for NaN.
template <class F>
SL_LANES_INLINE F min_lanes(const F& a, const F& b) {
  return select_lanes(b < a, b, a);
}
template <class F>
SL_LANES_INLINE F max_lanes(const F& a, const F& b) {
  return select_lanes(b > a, b, a);
}
template <class F>
SL_LANES_INLINE F fabs_lanes(const F& x) {
  using I = decltype(x < x);    // the signed integer vector of the same lanes
  return F(I(x) & 0x7fffffff);  // all but the sign bit
}
#if defined(__SSE__)
// Four lanes in one instruction each: minps(b, a) is b < a ? b : a lane by lane, NaN included.
template <>
SL_LANES_INLINE Float4 min_lanes<Float4>(const Float4& a, const Float4& b) {
  return Float4(_mm_min_ps(__m128(b), __m128(a)));
}
template <>
SL_LANES_INLINE Float4 max_lanes<Float4>(const Float4& a, const Float4& b) {
  return Float4(_mm_max_ps(__m128(b), __m128(a)));
}
#endif

inline unsigned lane_mask(Int4 m) {  // bit i set where lane i is true
#if defined(__SSE__)
  return unsigned(_mm_movemask_ps(__m128(m)));  // one instruction: the lanes' sign bits
#else
  return (unsigned(m[0]) & 1u) | (unsigned(m[1]) & 2u) | (unsigned(m[2]) & 4u) | (unsigned(m[3]) & 8u);
#endif
}
// The lanes of a 4-bit mask as a comparison result.
inline Int4 lanes_of(unsigned mask) {
  return Int4{-int32_t(mask & 1u), -int32_t((mask >> 1) & 1u), -int32_t((mask >> 2) & 1u), -int32_t((mask >> 3) & 1u)};
}

// A Box as two registers (lane 3 is 0), for clipping rays against it.
struct Box4 {
  Float4 lo{}, hi{};
  Box4() = default;
  explicit Box4(const Box& b) : lo{b.lo[0], b.lo[1], b.lo[2], 0.0f}, hi{b.hi[0], b.hi[1], b.hi[2], 0.0f} {}
};

// A Morton code: bit i of each cell index (below 1024) moved to bit 3 i (x), 3 i + 1 (y) and
// 3 i + 2 (z). The tree's spatial order of triangles (geometry.cpp) and the rays' order
// (ray_order.cpp) both sort by it.
inline uint32_t morton3(uint32_t x, uint32_t y, uint32_t z) {
  auto spread = [](uint32_t v) {
    v = (v | (v << 16)) & 0x030000FFu;
    v = (v | (v << 8)) & 0x0300F00Fu;
    v = (v | (v << 4)) & 0x030C30C3u;
    return (v | (v << 2)) & 0x09249249u;
  };
  return spread(x) | spread(y) << 1 | spread(z) << 2;
}

// The lane helpers for one float, so that one template serves a single ray and a packet's lanes.
inline float min_lanes(float a, float b) { return min_f(a, b); }
inline float max_lanes(float a, float b) { return max_f(a, b); }
inline float fabs_lanes(float x) { return std::fabs(x); }

inline bool finite3(const float* p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

}  // namespace sl
