// SPDX-License-Identifier: GPL-3.0-or-later
// A team of threads that run one function together and can wait for each other (Team::sync),
// so that a job in phases (a batch's ray sort, pass by pass, then its trace) starts its
// threads once. A thread costs tens of microseconds to start; the sort's passes take about a
// hundred each on 50k rays.
#pragma once
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

namespace sl {

class Team {
 public:
  struct Shared {
    std::atomic<int> arrived{0};
    std::atomic<unsigned> generation{0};
    std::atomic<bool> started{false};
    int size = 1;
  };
  Team(Shared& shared, int rank) : shared_(shared), rank_(rank) {}

  int rank() const { return rank_; }
  int size() const { return shared_.size; }
  // This member's share of count items: contiguous blocks in rank order, equal to within one.
  int64_t begin(int64_t count) const { return count * rank_ / shared_.size; }
  int64_t end(int64_t count) const { return count * (rank_ + 1) / shared_.size; }

  // Returns once every member has called it as many times as this one: what any member wrote
  // before it is visible to all after it. Spins briefly, then yields (a busy machine may run
  // the members on fewer cores than there are members).
  void sync() {
    if (shared_.size == 1) return;
    const unsigned generation = shared_.generation.load(std::memory_order_acquire);
    if (shared_.arrived.fetch_add(1, std::memory_order_acq_rel) + 1 == shared_.size) {
      shared_.arrived.store(0, std::memory_order_relaxed);
      shared_.generation.fetch_add(1, std::memory_order_release);
      return;
    }
    for (int spin = 0; shared_.generation.load(std::memory_order_acquire) == generation; ++spin)
      if (spin >= 64) std::this_thread::yield();
  }

 private:
  Shared& shared_;
  const int rank_;
};

// Runs body(team) on up to `threads` threads, this one among them, and returns when all are
// done. A thread that cannot be started leaves a smaller team: the size is fixed before any
// member runs. body must not throw.
template <class Body>
void run_team(int threads, Body body) {
  Team::Shared shared;
  std::vector<std::thread> pool;
  const int wanted = std::max(1, threads);
  pool.reserve(size_t(wanted - 1));  // may throw, but before any thread runs
  for (int rank = 1; rank < wanted; ++rank) {
    try {
      pool.emplace_back([&shared, &body, rank] {
        while (!shared.started.load(std::memory_order_acquire)) std::this_thread::yield();
        Team member(shared, rank);
        body(member);
      });
    } catch (...) {
      break;  // no thread to be had: the others share the work
    }
  }
  shared.size = int(pool.size()) + 1;
  shared.started.store(true, std::memory_order_release);
  Team leader(shared, 0);
  body(leader);
  for (auto& th : pool) th.join();
}

}  // namespace sl
