// SPDX-License-Identifier: GPL-3.0-or-later
#include "events.h"

namespace sl {
namespace build_events {

void radix_sort(std::vector<Event>& in, EventList& out) {
  constexpr int kDigit = 12, kBuckets = 1 << kDigit, kPasses = 3;  // 36 >= 34 bits
  const size_t n = in.size();
  static_assert(sizeof(uint32_t) * kPasses * kBuckets <= 64 * 1024, "the counts stay on the stack");
  uint32_t count[kPasses][kBuckets] = {};  // n < 2^31
  for (const Event& e : in) {
    const uint64_t key = position_type_key(e);
    for (int d = 0; d < kPasses; ++d) ++count[d][(key >> (kDigit * d)) & (kBuckets - 1)];
  }
  Event* src = in.data();
  Event* dst = out.data();
  for (int d = 0; d < kPasses; ++d) {
    uint32_t* c = count[d];
    const int shift = kDigit * d;
    if (n == 0 || c[(position_type_key(src[0]) >> shift) & (kBuckets - 1)] == n) continue;  // order stays
    uint32_t sum = 0;
    for (int v = 0; v < kBuckets; ++v) {
      const uint32_t here = c[v];
      c[v] = sum;
      sum += here;
    }
    for (size_t i = 0; i < n; ++i) dst[c[(position_type_key(src[i]) >> shift) & (kBuckets - 1)]++] = src[i];
    std::swap(src, dst);
  }
  if (src != out.data()) std::copy(src, src + n, out.data());
}

}  // namespace build_events
}  // namespace sl
