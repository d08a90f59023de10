// SPDX-License-Identifier: GPL-3.0-or-later
// Lane types for the ray packets (packet.h): four lanes in SSE registers, and eight in AVX2
// registers where the CPU has them.
//
// The packet code is written once over GCC/Clang vector types, generic in the lane count, and
// always inlined. Plain vector code needs no target option: outside an AVX2 function an 8-lane
// operation becomes two SSE ones, so no copy of it can hold an instruction the CPU lacks. The
// 8-lane walk is inlined into a few entry points marked target("avx2") (batch.cpp), which run
// only after a run-time check; nothing AVX2 is emitted anywhere else, so no shared inline
// function can be linked in an AVX2 copy (the trap of compiling a whole file with -mavx2).
// Functions passing 8-lane values are always inlined, so the calling convention GCC warns
// about for them outside AVX2 is never used (CMakeLists.txt turns that warning, -Wpsabi, off).
#pragma once
#include <cstdint>
#include <cstring>

#include "common.h"

// Eight lanes need the AVX2 entry points, on x86-64 with GCC or Clang. Not on Windows, where
// GCC does not align 32-byte stack slots (GCC bug 54412) and an AVX2 spill could fault.
#if defined(__x86_64__) && defined(__SSE__) && (defined(__GNUC__) || defined(__clang__)) && !defined(_WIN32)
#define SL_EIGHT_LANES 1
#else
#define SL_EIGHT_LANES 0
#endif

namespace sl {

struct Lanes4 {
  static constexpr int kWidth = 4;
  static constexpr unsigned kAll = 15u;
  using F = Float4;
  using I = Int4;
  static SL_LANES_INLINE unsigned mask(const I& m) { return lane_mask(m); }
  static SL_LANES_INLINE I of(unsigned bits) { return lanes_of(bits); }
};

typedef float Float8 __attribute__((vector_size(32)));
typedef int32_t Int8 __attribute__((vector_size(32)));

struct Lanes8 {
  static constexpr int kWidth = 8;
  static constexpr unsigned kAll = 255u;
  using F = Float8;
  using I = Int8;
  // Two four-lane masks: `movmskps` on each half (an AVX2 intrinsic here would need the
  // target option in every function that inlines it).
  static SL_LANES_INLINE unsigned mask(const I& m) {
    Int4 lo, hi;
    std::memcpy(&lo, &m, sizeof lo);
    std::memcpy(&hi, reinterpret_cast<const char*>(&m) + sizeof lo, sizeof hi);
    return lane_mask(lo) | lane_mask(hi) << 4;
  }
  static SL_LANES_INLINE I of(unsigned bits) {
    const I bit{1, 2, 4, 8, 16, 32, 64, 128};
    const int32_t b = int32_t(bits);
    return (I{b, b, b, b, b, b, b, b} & bit) != I{};
  }
};

}  // namespace sl
