// SPDX-License-Identifier: GPL-3.0-or-later
// The SAH build's events (build.cpp): where a triangle starts, ends or lies flat along one
// axis of a node, the order of them, one node's list of them on one axis and the memory such
// lists come from, and the root's sort.
#pragma once
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "common.h"

namespace sl {
namespace build_events {

enum : uint32_t { kEnd = 0, kPlanar = 1, kStart = 2 };

// key = type << 30 | triangle: comparing (pos, key) orders by position, type, triangle, so
// the order, and with it the tree, is the same on every platform and thread count.
struct Event {
  float pos;
  uint32_t key;
  uint32_t tri() const { return key & 0x3fffffffu; }
  uint32_t type() const { return key >> 30; }
};
inline bool event_less(const Event& a, const Event& b) {
  return a.pos < b.pos || (a.pos == b.pos && a.key < b.key);
}

// The order of event_less as one 64-bit integer: the position's bits made to order like
// float `<` (with -0 and +0 alike, as `<` has them), then the key.
inline uint64_t radix_key(const Event& e) {
  uint32_t b;
  std::memcpy(&b, &e.pos, 4);
  if ((b & 0x7fffffffu) == 0) b = 0;
  b = (b & 0x80000000u) ? ~b : (b | 0x80000000u);
  return uint64_t(b) << 32 | e.key;
}

// The event with radix key `key`, where its position is not -0.
inline Event from_radix_key(uint64_t key) {
  uint32_t b = uint32_t(key >> 32);
  b = (b & 0x80000000u) ? (b & 0x7fffffffu) : ~b;
  Event e;
  std::memcpy(&e.pos, &b, 4);
  e.key = uint32_t(key);
  return e;
}

// event_less, inlined into std::sort (a function pointer is not).
struct EventLess {
  bool operator()(const Event& a, const Event& b) const { return event_less(a, b); }
};

// One node's events on one axis, in memory taken from and handed back to a BufferPool. The
// contents are not initialised: every slot is written before it is read.
class EventList {
 public:
  Event* begin() { return mem_.get(); }
  Event* end() { return mem_.get() + size_; }
  const Event* begin() const { return mem_.get(); }
  const Event* end() const { return mem_.get() + size_; }
  Event* data() { return mem_.get(); }
  const Event* data() const { return mem_.get(); }
  size_t size() const { return size_; }
  size_t capacity() const { return capacity_; }
  // Sets the size to n, reallocating (contents lost) when the capacity is short.
  void resize_discard(size_t n) {
    if (n > capacity_) {
      mem_.reset(new Event[n]);
      capacity_ = n;
    }
    size_ = n;
  }
  void shrink(size_t n) { size_ = n; }  // n <= size()

 private:
  std::unique_ptr<Event[]> mem_;
  size_t size_ = 0, capacity_ = 0;
};

using EventLists = EventList[3];

// Event memory of one build thread. Every node takes six lists and gives back three, so
// reusing them spares the allocator. Free lists wait in size classes a quarter octave apart
// (at most 19% unused); the pool lives for one build only, so nothing stays allocated
// afterwards. Large lists (the few nodes near the root) go back to the allocator at once:
// kept, they would sit in classes no later node asks for, and double the build's memory.
class BufferPool {
 public:
  EventList take(size_t n) {
    EventList list;
    if (n == 0) return list;
    const int c = class_holding(n);
    std::vector<EventList>& bucket = free_[c];
    if (!bucket.empty()) {
      list = std::move(bucket.back());
      bucket.pop_back();
    }
    list.resize_discard(class_capacity(c));  // allocates only when the bucket was empty
    list.resize_discard(n);
    return list;
  }
  // A list too small for any class (only a root list can be) or too large to keep is freed.
  void give(EventList& list) {
    const size_t cap = list.capacity();
    if (cap >= class_capacity(0) && cap <= kKeepEvents) free_[class_within(cap)].push_back(std::move(list));
    list = EventList();
  }

 private:
  static constexpr int kSteps = 4;  // classes per octave
  static constexpr size_t kKeepEvents = size_t(1) << 16;  // 512 KB
  // 16, 20, 24, 28, 32, 40, 48, 56, 64, 80, ...: strictly increasing.
  static size_t class_capacity(int c) { return size_t(kSteps + c % kSteps) << (c / kSteps + 2); }
  static int octave_start(size_t n) {  // the first class of n's octave (n >= 16)
    const int log2_n = 63 - __builtin_clzll((unsigned long long)n);
    return kSteps * (log2_n - 4);
  }
  // The smallest class whose capacity is at least n (n >= 1).
  static int class_holding(size_t n) {
    if (n <= class_capacity(0)) return 0;
    int c = octave_start(n);
    while (class_capacity(c) < n) ++c;
    return c;
  }
  // The largest class whose capacity is at most cap (cap >= 16).
  static int class_within(size_t cap) {
    int c = octave_start(cap) + kSteps - 1;
    while (class_capacity(c) > cap) --c;
    return c;
  }
  std::vector<EventList> free_[64 * kSteps];
};

// The events of triangle `tri` with bounds `b` (in a node), written at out[0], out[1], out[2],
// each moved past what it wrote.
inline void put_events(Event** out, uint32_t tri, const Box& b) {
  for (int k = 0; k < 3; ++k) {
    if (b.lo[k] == b.hi[k]) {
      *out[k]++ = {b.lo[k], (kPlanar << 30) | tri};
    } else {
      *out[k]++ = {b.lo[k], (kStart << 30) | tri};
      *out[k]++ = {b.hi[k], (kEnd << 30) | tri};
    }
  }
}

// radix_key without the triangle: position and type in 34 bits, in the same order.
inline uint64_t position_type_key(const Event& e) { return radix_key(e) >> 30; }

// Sorts `in` by event_less into `out` (of the same size), using `in` as scratch: an LSD radix
// sort, 12 bits at a time, skipping digits that all events share. `in` lists its triangles in
// ascending order (each triangle's events together), and the sort is stable, so sorting on
// position and type alone leaves equal ones by triangle: three passes, not the five or six
// that the triangle's bits would add. No two events of a list compare equal (one per triangle
// and type), so this is the order std::sort gives. Does not allocate (the root's sorting
// threads must not throw).
void radix_sort(std::vector<Event>& in, EventList& out);

}  // namespace build_events
}  // namespace sl
