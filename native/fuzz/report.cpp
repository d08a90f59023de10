// SPDX-License-Identifier: GPL-3.0-or-later
#include "report.h"

#include <cstdio>
#include <cstdlib>

namespace fuzz {
namespace {

struct PrintAtExit {
  Counters c;
  ~PrintAtExit() {
    std::fprintf(stderr,
                 "sightline-fuzz: cases %lld builds %lld rays %lld compared %lld "
                 "(with a sure hit %lld, fully decided %lld) must-miss %lld leak-checks %lld "
                 "overflow-inconsistent %lld ta_a-expected zero-component %lld on-plane %lld negative-tmin %lld other-skip %lld "
                 "options-rejected %lld cancel-honoured %lld known-far-vertex-bugs %lld\n",
                 (long long)c.cases, (long long)c.builds, (long long)c.rays,
                 (long long)c.rays_compared, (long long)c.rays_with_sure_hit,
                 (long long)c.rays_decided, (long long)c.must_miss_rays,
                 (long long)c.leak_checks, (long long)c.overflow_inconsistent,
                 (long long)c.ta_a_expected_zero_component, (long long)c.ta_a_expected_on_plane,
                 (long long)c.ta_a_expected_negative_tmin, (long long)c.ta_a_expected_other_skip,
                 (long long)c.options_rejected, (long long)c.cancel_honoured, (long long)c.known_clip_bug);
  }
};

PrintAtExit& state() {
  static PrintAtExit s;
  return s;
}

void print_floats(const char* name, const std::vector<float>& v) {
  std::fprintf(stderr, "%s (%zu):", name, v.size() / 3);
  for (size_t i = 0; i < v.size(); ++i)
    std::fprintf(stderr, "%s%.9g", i % 3 == 0 ? "\n  " : " ", double(v[i]));
  std::fprintf(stderr, "\n");
}

}  // namespace

Counters& counters() { return state().c; }

std::string ray_text(const Case& c, size_t i) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "ray %zu: o=(%.9g, %.9g, %.9g) d=(%.9g, %.9g, %.9g) tmin=%.9g tmax=%.9g%s",
                i, double(c.origins[3 * i]), double(c.origins[3 * i + 1]), double(c.origins[3 * i + 2]),
                double(c.directions[3 * i]), double(c.directions[3 * i + 1]),
                double(c.directions[3 * i + 2]), double(c.tmin[i]), double(c.tmax[i]),
                c.origin_inside[i] ? " (origin inside the closed object)" : "");
  return buf;
}

void fail(const Case& c, const std::string& what) {
  std::fprintf(stderr, "\n==== sightline-fuzz FAILURE: %s\n", what.c_str());
  dump_scene(c);
  std::abort();
}

void dump_scene(const Case& c) {
  const SlBuildOptions& o = c.options;
  std::fprintf(stderr,
               "mode %d, scale %g offset %g, options: traversal %g intersection %g leaf %g duplicate %g "
               "empty_bonus %g max_leaf_size %d max_depth %d perfect_splits %d threads %d\n",
               c.mode, c.scale, c.offset, double(o.traversal_cost), double(o.intersection_cost),
               double(o.leaf_cost), double(o.duplicate_cost), double(o.empty_bonus), o.max_leaf_size,
               o.max_depth, o.perfect_splits, o.threads);
  print_floats("vertices", c.vertices);
  std::fprintf(stderr, "triangles (%zu):", c.triangles.size() / 3);
  for (size_t i = 0; i < c.triangles.size(); ++i)
    std::fprintf(stderr, "%s%d", i % 3 == 0 ? "\n  " : " ", c.triangles[i]);
  std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

}  // namespace fuzz
