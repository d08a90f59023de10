// SPDX-License-Identifier: GPL-3.0-or-later
#include "ray_order.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "batch.h"
#include "packet.h"

namespace sl {
namespace {

constexpr int64_t kFewestRays = 256;  // below this few packets form whatever the order
constexpr int64_t kSample = 1024;     // rays looked at to choose the order
// The origin's grid, 256^3: a coarser one (64^3, two sort passes instead of three) traced
// 1 to 3 % slower (neighbours share less cache), a finer one (1024^3) no faster; the sort is
// about 8 % of a shadow ray's instructions.
constexpr int kGridBits = 8;
static_assert(kGridBits <= 10, "morton3 (common.h) interleaves ten bits per axis");
constexpr uint32_t kCells = 1u << kGridBits;
constexpr int kKeyBits = 5 + 3 * kGridBits;
constexpr int kDigitBits = (kKeyBits + 2) / 3;  // three passes

// The axis of d's largest component, as setup_ray picks it (triangle.h).
int dominant_axis(const float* d) { return sl::dominant_axis(std::fabs(d[0]), std::fabs(d[1]), std::fabs(d[2])); }

// True when at least half of the pairs of batch rays (first(i), second(i)), i < pairs, could
// share a packet (could_share_packet). Only origins and directions count: the rays are set
// up over [0, inf], and one that cannot be set up (a zero or non-finite direction or origin)
// shares with none.
template <class First, class Second>
bool mostly_coherent(const RayBatch& b, int64_t pairs, First first, Second second, float spread) {
  int64_t coherent = 0;
  for (int64_t i = 0; i < pairs; ++i) {
    const int64_t x = first(i), y = second(i);
    Ray rx, ry;
    coherent += setup_ray(rx, b.origins + 3 * x, b.directions + 3 * x, 0.0f, kInf) &&
                setup_ray(ry, b.origins + 3 * y, b.directions + 3 * y, 0.0f, kInf) && could_share_packet(rx, ry, spread);
  }
  return 2 * coherent >= pairs;
}

// The sort key (5 + 3 kGridBits bits): the direction's signs and dominant axis on top (rays of
// a packet agree on them), then the origin's Morton code on a 2^kGridBits grid per axis over
// the scene box, finer than packets need (origins within 1/8 of the box).
// Not-a-number and far-off origins are clamped into the grid; they only lose coherence.
struct RayKey {
  Float4 lo4{}, scale4{};
  const Float4 last_cell4 = splat(float(kCells - 1));

  explicit RayKey(const Box& bounds) {
    for (int k = 0; k < 3; ++k) {
      const float extent = bounds.hi[k] - bounds.lo[k];
      lo4[k] = bounds.lo[k];
      scale4[k] = extent > 0.0f ? float(kCells) / extent : 0.0f;
    }
  }
  // Four-wide where it can be: the cells of the three axes at once (NaN and below the box go to
  // cell 0, beyond it to the last), the signs as one mask.
  uint32_t operator()(const float* o, const float* d) const {
    const Float4 o4{o[0], o[1], o[2], 0.0f}, d4{d[0], d[1], d[2], 0.0f};
    Float4 x = (o4 - lo4) * scale4;
    x = select_lanes(x > Float4{}, x, Float4{});
    x = select_lanes(x < last_cell4, x, last_cell4);
    const Int4 cell = __builtin_convertvector(x, Int4);
    const uint32_t code = morton3(uint32_t(cell[0]), uint32_t(cell[1]), uint32_t(cell[2]));
    const uint32_t signs = lane_mask(d4 > Float4{}) & 7u;
    const uint32_t major = uint32_t(dominant_axis(d));
    return signs << (3 * kGridBits + 2) | major << (3 * kGridBits) | code;
  }
};

constexpr int kPasses = (kKeyBits + kDigitBits - 1) / kDigitBits;
constexpr uint32_t kDigits = 1u << kDigitBits;
constexpr uint32_t kDigitMask = kDigits - 1;
inline uint32_t digit(uint64_t word, int pass) { return uint32_t(word >> (32 + pass * kDigitBits)) & kDigitMask; }

// Stable LSD radix sort of 64-bit words (the key above the ray's position), shared by a team:
// each member makes the keys of its block of rays and counts their digits for every pass; a
// pass whose digit is the same in every word is skipped; each pass scatters every member's
// block in rank order, so the order is the same for any team size. The buffers are not
// initialised: every slot is written before it is read.
struct RadixSort {
  const RayBatch& batch;
  const RayKey& key;
  std::unique_ptr<uint64_t[]> words, other;
  std::vector<uint32_t> counts;  // per member, per pass, per digit

  RadixSort(const RayBatch& b, const RayKey& k, int members)
      : batch(b),
        key(k),
        words(new uint64_t[size_t(b.count)]),
        other(new uint64_t[size_t(b.count)]),
        counts(size_t(members) * kPasses * kDigits) {}

  uint32_t* counts_of(int member, int pass) { return counts.data() + (size_t(member) * kPasses + pass) * kDigits; }

  void count_digits(const uint64_t* w, int64_t begin, int64_t end, int member, int pass) {
    uint32_t* c = counts_of(member, pass);
    std::fill(c, c + kDigits, 0u);
    for (int64_t i = begin; i < end; ++i) ++c[digit(w[i], pass)];
  }

  // Every member calls it; returns after a sync, with the batch's positions in `positions`.
  void run(Team& team, uint32_t* positions) {
    const int64_t n = batch.count, begin = team.begin(n), end = team.end(n);
    const int me = team.rank();
    uint64_t* src = words.get();
    uint64_t* dst = other.get();
    std::fill(counts_of(me, 0), counts_of(me, 0) + kPasses * kDigits, 0u);
    for (int64_t i = begin; i < end; ++i) {
      const uint64_t w = uint64_t(key(batch.origins + 3 * i, batch.directions + 3 * i)) << 32 | uint64_t(i);
      src[i] = w;
      for (int p = 0; p < kPasses; ++p) ++counts_of(me, p)[digit(w, p)];
    }
    team.sync();
    // Decided before any member recounts (below): these counts are then still every block's.
    bool skip[kPasses];
    for (int p = 0; p < kPasses; ++p) {
      skip[p] = false;
      for (uint32_t d = 0; d < kDigits && !skip[p]; ++d) {
        int64_t total = 0;
        for (int m = 0; m < team.size(); ++m) total += counts_of(m, p)[d];
        skip[p] = total == n;
      }
    }
    bool moved = false;
    for (int p = 0; p < kPasses; ++p) {
      if (skip[p]) continue;
      if (moved && team.size() > 1) {  // the blocks hold other words now (one block: the same)
        count_digits(src, begin, end, me, p);
        team.sync();
      }
      // This block's first slot per digit: every word of a lower digit, then this digit's
      // words in the blocks before this one.
      uint32_t start[kDigits];
      uint32_t lower = 0;
      for (uint32_t d = 0; d < kDigits; ++d) {
        uint32_t all = 0, earlier = 0;
        for (int m = 0; m < team.size(); ++m) {
          const uint32_t c = counts_of(m, p)[d];
          all += c;
          earlier += m < me ? c : 0u;
        }
        start[d] = lower + earlier;
        lower += all;
      }
      for (int64_t i = begin; i < end; ++i) {
        const uint64_t w = src[i];
        dst[start[digit(w, p)]++] = w;
      }
      team.sync();
      std::swap(src, dst);
      moved = true;
    }
    for (int64_t i = begin; i < end; ++i) positions[i] = uint32_t(src[i]);
    team.sync();
  }
};

// The L1 distance between rays i and i + 1 of the batch, origins and directions together.
float ray_step(const RayBatch& b, int64_t i) {
  float sum = 0.0f;
  for (int k = 0; k < 3; ++k)
    sum += std::fabs(b.origins[3 * i + 3 + k] - b.origins[3 * i + k]) +
           std::fabs(b.directions[3 * i + 3 + k] - b.directions[3 * i + k]);
  return sum;
}

// The row length of a batch that is an image in row order (a camera's rays, one per pixel, or
// a grid of receivers), else 0: along a row the rays step evenly, between rows they jump.
// Found from the first row and checked on up to eight more, so other coherent batches keep
// their order.
int64_t image_width(const RayBatch& b) {
  const int64_t n = b.count;
  const float step = ray_step(b, 0);
  if (!(step > 0.0f) || !(step < kInf)) return 0;
  auto even = [&](int64_t i) { return ray_step(b, i) <= 1.5f * step; };
  auto jump = [&](int64_t i) { return ray_step(b, i) > 3.0f * step; };
  int64_t w = 1;
  const int64_t limit = std::min<int64_t>(n / 8, int64_t(1) << 16);  // at least 8 rows
  while (w < limit && even(w - 1)) ++w;
  if (w < 8 || w >= limit || !jump(w - 1)) return 0;
  for (int64_t row = 1; row < 9 && (row + 1) * w <= n; ++row) {
    const int64_t first = row * w;
    if (!jump(first - 1) || !even(first) || !even(first + w / 2) || !even(first + w - 2)) return 0;
  }
  return w;
}

// Tile order for an image `w` rays wide, written into positions[0, n) by a team (each member
// its share of the tiles): 8x8 tiles in row order, each in Morton order, so a packet of eight
// covers a 4x2 block of pixels, not a strip of one row; then the right margin (w mod 8 columns)
// and the last rows (and a partial one) in row order, by the last member. Returns after a sync.
void image_tile_order(Team& team, int64_t n, int64_t w, uint32_t* positions) {
  const int64_t rows = n / w, tiles_x = w / 8, tiles_y = rows / 8, tiles = tiles_x * tiles_y;
  for (int64_t tile = team.begin(tiles); tile < team.end(tiles); ++tile) {
    const int64_t ty = tile / tiles_x, tx = tile % tiles_x;
    for (uint32_t t = 0; t < 64; ++t) {  // x in the even bits of t, y in the odd ones
      const uint32_t x = (t & 1u) | ((t >> 1) & 2u) | ((t >> 2) & 4u);
      const uint32_t y = ((t >> 1) & 1u) | ((t >> 2) & 2u) | ((t >> 3) & 4u);
      positions[64 * tile + t] = uint32_t((8 * ty + y) * w + 8 * tx + x);
    }
  }
  if (team.rank() == team.size() - 1) {
    uint32_t* out = positions + 64 * tiles;
    for (int64_t y = 0; y < 8 * tiles_y; ++y)
      for (int64_t x = 8 * tiles_x; x < w; ++x) *out++ = uint32_t(y * w + x);
    for (int64_t i = 8 * tiles_y * w; i < n; ++i) *out++ = uint32_t(i);
  }
  team.sync();
}

// How a batch is ordered, from an even sample:
//  - a coherent batch (camera rays in scanline order) keeps its order, unless it is an image in
//    row order: then by tiles (image_tile_order: 1.04x to 1.23x on the bench's camera rays,
//    in Python with the rays pre-ordered);
//  - otherwise it is sorted when a sorted sample becomes coherent: rays from receivers all
//    over a scene to one light do (neighbours head the same way), random rays do not (-9 % on
//    balls-10k: a sort is about 17 ns a ray, and a small scene is in cache anyway); these keep
//    their order and go one at a time.
enum class Plan { kKeep, kIncoherent, kImageTiles, kSort };
Plan plan_order(const RayBatch& batch, const RayKey& key, float spread, int64_t& width) {
  const int64_t n = batch.count;
  const int64_t step = std::max<int64_t>(2, n / kSample);
  const int64_t samples = std::min(n / step, kSample);
  auto spaced = [&](int64_t i) { return i * step; };
  if (mostly_coherent(batch, samples, spaced, [&](int64_t i) { return i * step + 1; }, spread)) {
    width = image_width(batch);
    return width ? Plan::kImageTiles : Plan::kKeep;
  }
  std::vector<uint64_t> words(static_cast<size_t>(samples));
  for (int64_t i = 0; i < samples; ++i) {
    const int64_t j = spaced(i);
    words[size_t(i)] = uint64_t(key(batch.origins + 3 * j, batch.directions + 3 * j)) << 32 | uint64_t(j);
  }
  std::sort(words.begin(), words.end());
  auto sorted = [&](int64_t i) { return int64_t(uint32_t(words[size_t(i)])); };
  return mostly_coherent(batch, samples - 1, sorted, [&](int64_t i) { return sorted(i + 1); }, spread)
             ? Plan::kSort
             : Plan::kIncoherent;
}

// SIGHTLINE_RAY_ORDER: "input" keeps the given order, "sorted" sorts every batch big enough
// (the fuzzer's setting, so that odd rays meet the sort), anything else lets the sample decide.
enum class OrderMode { kAuto, kInput, kSorted };
OrderMode order_mode() {
  static const OrderMode mode = [] {
    const char* v = std::getenv("SIGHTLINE_RAY_ORDER");
    if (v && std::strcmp(v, "input") == 0) return OrderMode::kInput;
    if (v && std::strcmp(v, "sorted") == 0) return OrderMode::kSorted;
    return OrderMode::kAuto;
  }();
  return mode;
}

}  // namespace

struct RayOrdering::Job {
  Plan plan = Plan::kKeep;
  int64_t width = 0;
  RayKey key;
  std::unique_ptr<RadixSort> sort;
  Job(const Box& bounds) : key(bounds) {}
};

RayOrdering::RayOrdering(const RayBatch& batch, const Box& bounds, float spread, int members) : batch_(batch) {
  const int64_t n = batch.count;
  const OrderMode mode = order_mode();
  if (n < kFewestRays || n > int64_t(UINT32_MAX) || mode == OrderMode::kInput) return;
  job_.reset(new Job(bounds));
  job_->plan = mode == OrderMode::kSorted ? Plan::kSort : plan_order(batch, job_->key, spread, job_->width);
  if (job_->plan == Plan::kIncoherent) order_.packets = false;
  if (job_->plan == Plan::kImageTiles || job_->plan == Plan::kSort) order_.positions.resize(size_t(n));
  if (job_->plan == Plan::kSort) job_->sort.reset(new RadixSort(batch, job_->key, std::max(1, members)));
  order_.sorted = job_->plan == Plan::kSort;
}

RayOrdering::~RayOrdering() = default;

void RayOrdering::lay_out(Team& team) {
  if (!job_) return;
  if (job_->plan == Plan::kImageTiles) image_tile_order(team, batch_.count, job_->width, order_.positions.data());
  if (job_->plan == Plan::kSort) job_->sort->run(team, order_.positions.data());
}

TraceOrder coherent_order(const RayBatch& batch, const Box& bounds, float spread, int threads) {
  RayOrdering ordering(batch, bounds, spread, threads);
  run_team(threads, [&](Team& team) { ordering.lay_out(team); });
  return ordering.take();
}

}  // namespace sl
