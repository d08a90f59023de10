// SPDX-License-Identifier: GPL-3.0-or-later
#include "inside.h"

#include <algorithm>
#include <cmath>

namespace fuzz {
namespace {

// Coordinates this far inside (relative to the largest coordinate) survive float32 rounding
// of t and of the watertight test many times over.
constexpr double kInsideMargin = 0x1p-12;
constexpr double kSmallest = 1e-15, kLargest = 1e15;

struct V3 { double x, y, z; };
V3 at(const Case& c, int i) { return {c.vertices[3 * i], c.vertices[3 * i + 1], c.vertices[3 * i + 2]}; }
V3 sub(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
double norm(V3 a) { return std::sqrt(dot(a, a)); }
double max_abs(V3 a) { return std::max({std::fabs(a.x), std::fabs(a.y), std::fabs(a.z)}); }

bool usable_coordinate(double x) {
  return std::isfinite(x) && std::fabs(x) <= kLargest;
}

}  // namespace

bool strictly_inside_closed_object(const Case& c, const float of[3]) {
  int n = c.mode == SCENE_TETRA ? 4 : c.mode == SCENE_BOX ? 8 : 0;
  if (n == 0) return false;
  V3 o{of[0], of[1], of[2]};
  double magnitude = max_abs(o);
  for (int i = 0; i < n; ++i) {
    V3 p = at(c, i);
    for (double x : {p.x, p.y, p.z})
      if (!usable_coordinate(x)) return false;
    magnitude = std::max(magnitude, max_abs(p));
  }
  if (!usable_coordinate(magnitude)) return false;
  double margin = kInsideMargin * magnitude;
  if (c.mode == SCENE_BOX) {
    V3 lo = at(c, 0), hi = at(c, 7);
    double l[3] = {lo.x, lo.y, lo.z}, h[3] = {hi.x, hi.y, hi.z}, q[3] = {o.x, o.y, o.z};
    for (int k = 0; k < 3; ++k) {
      double a = std::min(l[k], h[k]), b = std::max(l[k], h[k]);
      if (b - a < kSmallest || b - a < 4 * margin) return false;
      if (q[k] - a < margin || b - q[k] < margin) return false;
    }
    return true;
  }
  // Tetrahedron: well shaped (volume against the longest edge cubed), and the origin is
  // at least `margin` from each face plane, on the inner side.
  V3 p[4] = {at(c, 0), at(c, 1), at(c, 2), at(c, 3)};
  double longest = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) longest = std::max(longest, norm(sub(p[i], p[j])));
  if (longest < kSmallest) return false;
  double volume6 = std::fabs(dot(sub(p[1], p[0]), cross(sub(p[2], p[0]), sub(p[3], p[0]))));
  if (volume6 < 1e-2 * longest * longest * longest) return false;
  const int faces[4][4] = {{0, 1, 2, 3}, {0, 3, 1, 2}, {0, 2, 3, 1}, {1, 3, 2, 0}};
  for (const auto& f : faces) {
    V3 n3 = cross(sub(p[f[1]], p[f[0]]), sub(p[f[2]], p[f[0]]));
    double len = norm(n3);
    double side_o = dot(n3, sub(o, p[f[0]])) / len;
    double side_apex = dot(n3, sub(p[f[3]], p[f[0]])) / len;
    if (side_apex < 0) side_o = -side_o;
    if (side_o < margin || side_o < 1e-3 * longest) return false;
  }
  return true;
}

}  // namespace fuzz
