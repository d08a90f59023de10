// SPDX-License-Identifier: GPL-3.0-or-later
#include "fuzz_input.h"

#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

namespace fuzz {
namespace {

const float kInf = std::numeric_limits<float>::infinity();
const float kNaN = std::numeric_limits<float>::quiet_NaN();

// Positions that break naive code: signed zeros, denormals, the float range's ends,
// non-finite values, and values whose neighbours are far apart.
const float kSpecialPositions[] = {
    0.0f,  -0.0f,    1.0f,    -1.0f,    0.5f,     1e-6f,   -1e-6f,   1e6f,
    -1e6f, 1e30f,    -1e30f,  FLT_MAX,  -FLT_MAX, FLT_MIN, 1e-40f,   kNaN,
    kInf,  -kInf,    100000.125f, 3e-39f, 16777216.0f, 16777218.0f, 0.1f, 1.0f / 3.0f,
    0x1p-20f, 1e15f, 1e-15f, -0.25f, 2.0f, 4.0f, -4.0f, 1e20f};

const float kSpecialDirections[] = {
    0.0f, -0.0f, 1.0f,  -1.0f, 1e-20f, -1e-20f, 1e20f, kNaN,
    kInf, -kInf, 1e-40f, FLT_MAX, 0.5f, 1e-7f, 3.0f, -2.0f};

// Mostly the defaults (0, inf); t = 1 is where aimed rays reach their target.
const float kTmin[] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f,  0.0f,  0.0f,   0.0f,
                       1e-4f, 0.5f, 1.0f, -1.0f, -kInf, kNaN, 1e-30f, 0.25f};
const float kTmax[] = {kInf, kInf, kInf, kInf, kInf, kInf, kInf,  kInf,
                       1.0f, 0.5f, 2.0f, 0.0f, 1e-4f, kNaN, 1e30f, 0.75f};

// Scene placements: unit scale, tiny, huge, far from the origin, mixed.
const double kScales[][2] = {{1.0, 0.0},  {1e-6, 0.0}, {1e6, 0.0},  {1.0, 1e5},
                             {1e-3, 1e3}, {1e3, -1e6}, {0.1, 0.3},  {1e-20, 0.0}};

template <size_t N>
float pick(const float (&table)[N], uint8_t b) { return table[b % N]; }

struct Decoder {
  Reader& r;
  double scale, offset;

  float position() {
    uint8_t tag = r.byte();
    if (tag < 224) return float(((tag - 112) / 8.0) * scale + offset);
    if (tag < 248) return pick(kSpecialPositions, uint8_t(tag - 224));
    return r.raw_float();
  }
  float direction() {
    uint8_t tag = r.byte();
    if (tag < 224) return float((tag - 112) / 8.0);
    if (tag < 248) return pick(kSpecialDirections, uint8_t(tag - 224));
    return r.raw_float();
  }
  float weight() { return r.byte() / 255.0f; }
};

void push3(std::vector<float>& v, float x, float y, float z) {
  v.push_back(x); v.push_back(y); v.push_back(z);
}

void options_from(uint8_t b, bool no_perfect_splits, bool build_threads, SlBuildOptions& o) {
  sl_build_options_default(&o);
  const int32_t leaf[] = {o.max_leaf_size, 1, 2, 8};
  const int32_t depth[] = {0, 1, 4, 100};
  const float isect[] = {o.intersection_cost, 1.5f, 15.0f, 1000.0f};
  const float bonus[] = {o.empty_bonus, 0.0f, 0.9f, 0.5f};
  o.max_leaf_size = leaf[b & 3];
  o.max_depth = depth[(b >> 2) & 3];
  o.intersection_cost = isect[(b >> 4) & 3];
  o.empty_bonus = bonus[(b >> 6) & 3];
  o.perfect_splits = no_perfect_splits ? 0 : 1;
  o.threads = build_threads ? 2 : 1;
}

void add_tetra(Decoder& dec, Case& c) {
  for (int i = 0; i < 4; ++i) push3(c.vertices, dec.position(), dec.position(), dec.position());
  const int32_t faces[] = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
  c.triangles.assign(faces, faces + 12);
  c.closed_triangles = 4;
}

void add_box(Decoder& dec, Case& c) {
  float lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = dec.position();
  for (int k = 0; k < 3; ++k) hi[k] = dec.position();
  uint8_t diagonals = dec.r.byte();
  for (int i = 0; i < 8; ++i)
    push3(c.vertices, (i & 1) ? hi[0] : lo[0], (i & 2) ? hi[1] : lo[1], (i & 4) ? hi[2] : lo[2]);
  // Faces as corner quads (a, b, c, d) in cyclic order; bit f picks the diagonal.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int f = 0; f < 6; ++f) {
    const int* q = quads[f];
    if ((diagonals >> f) & 1) {
      const int32_t t[] = {q[0], q[1], q[2], q[0], q[2], q[3]};
      c.triangles.insert(c.triangles.end(), t, t + 6);
    } else {
      const int32_t t[] = {q[0], q[1], q[3], q[1], q[2], q[3]};
      c.triangles.insert(c.triangles.end(), t, t + 6);
    }
  }
  c.closed_triangles = 12;
}

int closed_vertex_count(const Case& c) {
  return c.mode == SCENE_TETRA ? 4 : c.mode == SCENE_BOX ? 8 : 0;
}

void vertex(const Case& c, size_t i, float out[3]) {
  for (int k = 0; k < 3; ++k) out[k] = c.vertices[3 * i + k];
}

// A point strictly inside the closed object: all weights at least 1/16.
void inside_point(Decoder& dec, const Case& c, float out[3]) {
  if (c.mode == SCENE_TETRA) {
    double w[4], sum = 0;
    for (double& x : w) sum += (x = 1 + dec.r.byte() % 15);
    for (int k = 0; k < 3; ++k) {
      double p = 0;
      for (int i = 0; i < 4; ++i) p += w[i] / sum * c.vertices[3 * i + k];
      out[k] = float(p);
    }
  } else {
    for (int k = 0; k < 3; ++k) {
      double f = (1 + dec.r.byte() % 14) / 16.0;
      double lo = c.vertices[k], hi = c.vertices[3 * 7 + k];
      out[k] = float(lo + f * (hi - lo));
    }
  }
}

void surface_point(Decoder& dec, const Case& c, float out[3]) {
  size_t tri = dec.r.byte() % (c.triangles.size() / 3);
  float a = dec.weight(), b = dec.weight();
  if (a + b > 1) { a = 1 - a; b = 1 - b; }
  float p0[3], p1[3], p2[3];
  vertex(c, c.triangles[3 * tri], p0);
  vertex(c, c.triangles[3 * tri + 1], p1);
  vertex(c, c.triangles[3 * tri + 2], p2);
  for (int k = 0; k < 3; ++k) out[k] = p0[k] + a * (p1[k] - p0[k]) + b * (p2[k] - p0[k]);
}

void edge_point(Decoder& dec, const Case& c, size_t first, size_t count, float out[3]) {
  size_t i = first + dec.r.byte() % count, j = first + dec.r.byte() % count;
  // 0, 1/2, 1/4, 3/4 are exact; other weights land near the edge.
  const float exact[] = {0.0f, 0.5f, 0.25f, 0.75f};
  uint8_t wb = dec.r.byte();
  float w = wb < 128 ? exact[wb % 4] : dec.weight();
  float a[3], b[3];
  vertex(c, i, a);
  vertex(c, j, b);
  for (int k = 0; k < 3; ++k) out[k] = a[k] + w * (b[k] - a[k]);
}

void add_ray(Decoder& dec, Case& c, bool first_ray) {
  Reader& r = dec.r;
  const size_t nv = c.vertices.size() / 3;
  const size_t ncv = size_t(closed_vertex_count(c));
  const bool has_tris = !c.triangles.empty();
  float o[3], d[3], target[3];
  uint8_t inside = 0;
  switch (r.byte() % 8) {
    case 1: vertex(c, r.byte() % nv, o); break;
    case 2: edge_point(dec, c, 0, nv, o); break;
    case 3:
      if (has_tris) { surface_point(dec, c, o); break; }
      [[fallthrough]];
    case 4:
      if (ncv) { inside_point(dec, c, o); inside = 1; break; }
      [[fallthrough]];
    case 5: {
      for (float& x : o) x = dec.position();
      int axis = r.byte() % 3;
      o[axis] = c.vertices[3 * (r.byte() % nv) + axis];
      break;
    }
    case 6:
      if (ncv) {  // on the closed object's surface: the floor and wall shadow-ray case
        if (c.mode == SCENE_BOX) {
          inside_point(dec, c, o);
          int axis = r.byte() % 3;
          o[axis] = c.vertices[(r.byte() & 1 ? 3 * 7 : 0) + axis];
        } else {
          surface_point(dec, c, o);
        }
        break;
      }
      [[fallthrough]];
    default:
      for (float& x : o) x = dec.position();
  }
  // Directions: aimed at vertices, edges and faces (the watertightness cases), axis-aligned
  // with signed zeros, lying in a coordinate plane, zero or NaN, or from the palette.
  bool aimed = false, filled = true;
  uint8_t kind = r.byte() % 12;
  if (kind >= 8) kind = 3;  // aims at face interiors give sure hits: make them common
  switch (kind) {
    case 1: vertex(c, r.byte() % nv, target); aimed = true; break;
    case 2: edge_point(dec, c, 0, nv, target); aimed = true; break;
    case 3:
      if (has_tris) { surface_point(dec, c, target); aimed = true; }
      else filled = false;
      break;
    case 6:
      if (ncv) { edge_point(dec, c, 0, ncv, target); aimed = true; }
      else filled = false;
      break;
    case 4: {
      uint8_t b = r.byte();
      for (int k = 0; k < 3; ++k) d[k] = ((b >> (2 + k)) & 1) ? -0.0f : 0.0f;
      d[b % 3] = ((b >> 5) & 1) ? -1.0f : dec.direction();
      break;
    }
    case 5: {
      for (float& x : d) x = dec.direction();
      uint8_t b = r.byte();
      d[b % 3] = (b & 4) ? -0.0f : 0.0f;
      break;
    }
    case 7: {
      uint8_t b = r.byte();
      for (int k = 0; k < 3; ++k) d[k] = ((b >> k) & 1) ? -0.0f : 0.0f;
      if (b & 8) d[b % 3] = kNaN;
      break;
    }
    default:
      filled = false;
  }
  if (aimed) {
    for (int k = 0; k < 3; ++k) d[k] = target[k] - o[k];
  } else if (!filled) {
    for (float& x : d) x = dec.direction();
  }
  c.origins.insert(c.origins.end(), o, o + 3);
  c.directions.insert(c.directions.end(), d, d + 3);
  c.origin_inside.push_back(inside);
  if (first_ray || c.per_ray_bounds) {
    c.tmin.push_back(pick(kTmin, r.byte()));
    c.tmax.push_back(pick(kTmax, r.byte()));
  } else {
    c.tmin.push_back(c.tmin[0]);
    c.tmax.push_back(c.tmax[0]);
  }
}

}  // namespace

float Reader::raw_float() {
  uint8_t b[4] = {byte(), byte(), byte(), byte()};
  float f;
  std::memcpy(&f, b, 4);
  return f;
}

Case decode(const uint8_t* data, size_t size) {
  Reader r(data, size);
  Case c;
  uint8_t flags = r.byte();
  c.mode = flags & 3;
  c.per_ray_bounds = flags & 4;
  c.check_threads = flags & 8;
  c.probe_invalid = flags & 16;
  c.probe_cancel = flags & 32;
  const double* placement = kScales[r.byte() % 8];
  c.scale = placement[0];
  c.offset = placement[1];
  // SIGHTLINE_FUZZ_SERIAL (set by `make fuzz-ci`) builds every tree on one thread: libFuzzer's
  // coverage counters are plain increments, so two build threads running the same code lose
  // counts at random, and the run's corpus (and verdict) would differ from run to run.
  static const bool serial = std::getenv("SIGHTLINE_FUZZ_SERIAL") != nullptr;
  options_from(r.byte(), flags & 64, !serial && (flags & 128), c.options);
  Decoder dec{r, c.scale, c.offset};

  if (c.mode == SCENE_TETRA) add_tetra(dec, c);
  if (c.mode == SCENE_BOX) add_box(dec, c);
  size_t first_extra = c.vertices.size() / 3;
  size_t extra_vertices = r.byte() % 29;
  if (first_extra + extra_vertices < 3) extra_vertices = 3 - first_extra;
  for (size_t i = 0; i < extra_vertices; ++i)
    push3(c.vertices, dec.position(), dec.position(), dec.position());
  const size_t nv = c.vertices.size() / 3;
  size_t extra_triangles = r.byte() % 40;
  for (size_t i = 0; i < 3 * extra_triangles; ++i) c.triangles.push_back(int32_t(r.byte() % nv));
  if (c.mode == SCENE_COPIES && !c.triangles.empty()) {
    // Many identical and index-permuted copies of one triangle: the build must terminate.
    size_t copies = r.byte() % 64;
    int32_t a = c.triangles[0], b = c.triangles[1], t = c.triangles[2];
    for (size_t i = 0; i < copies; ++i) {
      const int32_t perm[3][3] = {{a, b, t}, {b, t, a}, {t, b, a}};
      c.triangles.insert(c.triangles.end(), perm[i % 3], perm[i % 3] + 3);
    }
  }
  size_t rays = 1 + r.byte() % 32;
  for (size_t i = 0; i < rays; ++i) add_ray(dec, c, i == 0);
  c.weird_option = r.byte();
  return c;
}

}  // namespace fuzz
