// SPDX-License-Identifier: GPL-3.0-or-later
// Failure reports (the whole case, readable, then abort so libFuzzer keeps the input) and the
// run's counters, printed when the fuzzer exits.
#ifndef SIGHTLINE_FUZZ_REPORT_H
#define SIGHTLINE_FUZZ_REPORT_H

#include <cstdint>
#include <string>

#include "fuzz_input.h"

namespace fuzz {

struct Counters {
  int64_t cases = 0, builds = 0, rays = 0;
  int64_t rays_compared = 0;      // judged against the oracle (not sanity-only)
  int64_t rays_with_sure_hit = 0;
  int64_t rays_decided = 0;       // no triangle within the margin: the answer is fully judged
  int64_t must_miss_rays = 0;     // zero/NaN direction or tmin > tmax
  int64_t leak_checks = 0;        // origins strictly inside a closed object
  int64_t overflow_inconsistent = 0;  // intersect and occluded differ on a float32-overflow hit
  int64_t ta_a_expected_zero_component = 0;
  int64_t ta_a_expected_on_plane = 0;
  int64_t ta_a_expected_negative_tmin = 0;
  int64_t ta_a_expected_other_skip = 0;  // vertex on a split plane, far-away rounding
  int64_t known_clip_bug = 0;     // far-vertex clip and t bugs, only with SIGHTLINE_FUZZ_KNOWN=1
  int64_t options_rejected = 0;   // weird build options refused with a message
  int64_t cancel_honoured = 0;
};

Counters& counters();

[[noreturn]] void fail(const Case& c, const std::string& what);
void dump_scene(const Case& c);
std::string ray_text(const Case& c, size_t i);

}  // namespace fuzz

#endif
