// SPDX-License-Identifier: GPL-3.0-or-later
// The driver's corpus: hand-built hard cases and seeded random scenes and rays.
// Everything is built from integers, exact binary fractions, + - * / and sqrt (all correctly
// rounded by IEEE 754), never from libm's sin/exp/... or std:: distributions, whose results
// may differ between the Linux and the Windows C runtime.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

struct Vec3 {
  float x, y, z;
};

struct Scene {
  std::vector<float> vertices;     // (n,3)
  std::vector<int32_t> triangles;  // (m,3)
  int32_t add_vertex(Vec3 p);
  void add_triangle(int32_t a, int32_t b, int32_t c);
  void add_triangle(Vec3 a, Vec3 b, Vec3 c);
  int64_t vertex_count() const { return int64_t(vertices.size() / 3); }
  int64_t triangle_count() const { return int64_t(triangles.size() / 3); }
};

struct Rays {
  std::vector<float> origins, directions, tmin, tmax;
  void add(Vec3 o, Vec3 d, float t0, float t1);
  int64_t count() const { return int64_t(tmin.size()); }
};

struct Case {
  std::string name;
  Scene scene;
  Rays rays;
  bool shared_t = false;  // pass tmin/tmax as one shared value (stride 0): rays' first entries
  bool tweak_build = false;  // Mitsuba's costs and no perfect splits instead of the defaults
  int64_t inside_rays = 0;   // the first rays start inside a closed mesh: a miss is a leak
};

// splitmix64: a tiny integer generator whose output is the same on every platform.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t next();
  float unit();                      // [0, 1), a multiple of 2^-24, exact
  float range(float lo, float hi);   // lo + (hi - lo) * unit()
  uint32_t below(uint32_t n);        // [0, n)
 private:
  uint64_t state_;
};

std::vector<Case> hard_cases();
// `scale` multiplies the random scenes' triangle and ray counts (1 = the CI corpus).
std::vector<Case> random_cases(uint64_t seed, int scale);

// 64-bit FNV-1a of a case's inputs, so a comparison can tell input drift from result drift.
uint64_t input_digest(const Case& c);
