// SPDX-License-Identifier: GPL-3.0-or-later
#include "corpus.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <utility>

namespace {

const float kInf = std::numeric_limits<float>::infinity();
const float kNaN = std::numeric_limits<float>::quiet_NaN();

Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
Vec3 normalize(Vec3 a) {
  const float len = std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);  // sqrt is correctly rounded
  return {a.x / len, a.y / len, a.z / len};
}

// --- meshes --------------------------------------------------------------------------------

void add_quad(Scene& s, Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
  const int32_t ia = s.add_vertex(a), ib = s.add_vertex(b), ic = s.add_vertex(c), id = s.add_vertex(d);
  s.add_triangle(ia, ib, ic);
  s.add_triangle(ia, ic, id);
}

// A closed box with 8 shared corners.
void add_box(Scene& s, Vec3 lo, Vec3 hi) {
  int32_t v[8];
  for (int i = 0; i < 8; ++i) s.add_vertex({i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z});
  for (int i = 0; i < 8; ++i) v[i] = int32_t(s.vertex_count()) - 8 + i;
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    s.add_triangle(v[f[0]], v[f[1]], v[f[2]]);
    s.add_triangle(v[f[0]], v[f[2]], v[f[3]]);
  }
}

// A closed cube whose faces are n x n grids; every coordinate comes from one formula per axis,
// so vertices on shared edges are bit-identical.
float grid_coord(float lo, float hi, int i, int n) { return lo + (hi - lo) * float(i) / float(n); }

void add_grid_cube(Scene& s, Vec3 lo, Vec3 hi, int n, std::vector<Vec3>& vertices_out,
                   std::vector<Vec3>& edge_midpoints_out) {
  const float l[3] = {lo.x, lo.y, lo.z}, h[3] = {hi.x, hi.y, hi.z};
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      std::vector<int32_t> ids;
      for (int j = 0; j <= n; ++j) {
        for (int i = 0; i <= n; ++i) {
          float p[3];
          p[axis] = side ? h[axis] : l[axis];
          p[u] = grid_coord(l[u], h[u], i, n);
          p[v] = grid_coord(l[v], h[v], j, n);
          vertices_out.push_back({p[0], p[1], p[2]});
          ids.push_back(s.add_vertex({p[0], p[1], p[2]}));
        }
      }
      const size_t first = vertices_out.size() - ids.size();
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const int32_t a = ids[j * (n + 1) + i], b = a + 1, c = a + n + 2, d = a + n + 1;
          s.add_triangle(a, b, c);
          s.add_triangle(a, c, d);
          // Midpoints of the edges a-b, a-d and the diagonal a-c (exact binary fractions).
          const Vec3 pa = vertices_out[first + size_t(j * (n + 1) + i)];
          for (int32_t other : {b, d, c})
            edge_midpoints_out.push_back((pa + vertices_out[first + size_t(other - ids[0])]) * 0.5f);
        }
      }
    }
  }
}

// Octahedron subdivided `levels` times and pushed onto a sphere; midpoints are shared through
// an edge map, so the mesh is closed.
void add_sphere(Scene& s, Vec3 center, float radius, int levels, std::vector<Vec3>& vertices_out,
                std::vector<std::pair<int32_t, int32_t>>& edges_out) {
  std::vector<Vec3> unit = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<int32_t> tris = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int32_t, int32_t>, int32_t> mid;
    auto midpoint = [&](int32_t a, int32_t b) {
      const auto key = std::make_pair(a < b ? a : b, a < b ? b : a);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      unit.push_back(normalize((unit[size_t(a)] + unit[size_t(b)]) * 0.5f));
      const int32_t id = int32_t(unit.size()) - 1;
      mid[key] = id;
      return id;
    };
    std::vector<int32_t> next;
    for (size_t t = 0; t < tris.size(); t += 3) {
      const int32_t a = tris[t], b = tris[t + 1], c = tris[t + 2];
      const int32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      const int32_t out[12] = {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca};
      next.insert(next.end(), out, out + 12);
    }
    tris.swap(next);
  }
  const int32_t base = int32_t(s.vertex_count());
  for (const Vec3& u : unit) {
    const Vec3 p = center + u * radius;
    vertices_out.push_back(p);
    s.add_vertex(p);
  }
  std::map<std::pair<int32_t, int32_t>, bool> seen;
  for (size_t t = 0; t < tris.size(); t += 3) {
    s.add_triangle(base + tris[t], base + tris[t + 1], base + tris[t + 2]);
    for (int e = 0; e < 3; ++e) {
      const int32_t a = tris[t + e], b = tris[t + (e + 1) % 3];
      const auto key = std::make_pair(a < b ? a : b, a < b ? b : a);
      if (!seen[key]) {
        seen[key] = true;
        edges_out.push_back(key);
      }
    }
  }
}

// --- the room: floor, walls, a box on the floor and a thin panel ---------------------------
// Axis-aligned faces at exact coordinates, so split planes run through surfaces and origins.

struct Transform {
  float scale = 1;
  Vec3 offset{0, 0, 0};
  Vec3 point(Vec3 p) const { return p * scale + offset; }
};

void add_room(Scene& s, const Transform& xf) {
  Scene local;
  add_box(local, {-4, -4, 0}, {4, 4, 4});
  add_box(local, {-1, -1, 0}, {1, 1, 2});
  add_quad(local, {2, -1, 0}, {2, 1, 0}, {2, 1, 3}, {2, -1, 3});
  const int32_t base = int32_t(s.vertex_count());
  for (size_t i = 0; i < local.vertices.size(); i += 3)
    s.add_vertex(xf.point({local.vertices[i], local.vertices[i + 1], local.vertices[i + 2]}));
  for (size_t i = 0; i < local.triangles.size(); i += 3)
    s.add_triangle(base + local.triangles[i], base + local.triangles[i + 1], base + local.triangles[i + 2]);
}

// Shadow segments from points on the floor, a wall and the box top to lights (tmax = 1),
// and back from a light to the floor (segments that end exactly on a plane).
void add_room_shadow_rays(Rays& r, const Transform& xf) {
  const Vec3 lights[2] = {{0.5f, 0.25f, 3.5f}, {-3, 3, 1}};
  auto segment = [&](Vec3 p, Vec3 light) {
    const Vec3 o = xf.point(p), l = xf.point(light);
    r.add(o, l - o, 0, 1);
    r.add(o, l - o, 1e-4f, 1);
    r.add(l, o - l, 0, 1);
  };
  for (int i = -7; i <= 7; ++i)
    for (int j = -7; j <= 7; ++j) segment({i * 0.5f, j * 0.5f, 0}, lights[0]);
  for (int j = -7; j <= 7; ++j)
    for (int k = 0; k <= 8; ++k) segment({-4, j * 0.5f, k * 0.5f}, lights[0]);
  for (int i = -4; i <= 4; ++i)
    for (int j = -4; j <= 4; ++j) {
      segment({i * 0.25f, j * 0.25f, 2}, lights[0]);
      segment({i * 0.25f, j * 0.25f, 2}, lights[1]);
    }
}

// Every direction whose components come from {+0, -0, 1, -1, 0.5}, from origins on planes.
void add_signed_zero_rays(Rays& r, const Transform& xf) {
  const Vec3 origins[5] = {{0.5f, 0.5f, 1}, {1, 0.5f, 1}, {0, 0, 0}, {2, 0, 1.5f}, {-1, -1, 2}};
  const float comps[5] = {0.0f, -0.0f, 1.0f, -1.0f, 0.5f};
  for (const Vec3& o : origins)
    for (float x : comps)
      for (float y : comps)
        for (float z : comps) r.add(xf.point(o), Vec3{x, y, z} * xf.scale, 0, kInf);
}

Case room_case(const std::string& name, const Transform& xf) {
  Case c;
  c.name = name;
  add_room(c.scene, xf);
  add_room_shadow_rays(c.rays, xf);
  add_signed_zero_rays(c.rays, xf);
  return c;
}

// --- the hard cases ------------------------------------------------------------------------

Case in_plane_case() {
  Case c;
  c.name = "rays_in_split_planes";
  add_room(c.scene, Transform{});
  Rays& r = c.rays;
  const float xs[9] = {-3.5f, -1, -0.5f, 0, 0.5f, 1, 1.5f, 2, 3};
  const Vec3 floor_dirs[4] = {{0, 1, 0.0f}, {0, 1, -0.0f}, {0.25f, 1, 0}, {-0.25f, 1, -0.0f}};
  for (float x : xs)
    for (const Vec3& d : floor_dirs) r.add({x, -3.5f, 0}, d, 0, kInf);
  const Vec3 side_dirs[3] = {{0.0f, 1, 0}, {-0.0f, 1, 0.25f}, {-0.0f, 1, -0.25f}};
  for (float z : {0.5f, 1.0f, 1.5f, 2.0f})
    for (const Vec3& d : side_dirs) r.add({1, -3, z}, d, 0, kInf);
  for (float y : {-1.0f, -0.5f, 0.0f, 0.5f, 1.0f})
    for (const Vec3& d : {Vec3{1, 0, 0}, Vec3{1, 0.125f, -0.0f}, Vec3{1, -0.0f, 0.0f}}) r.add({-3, y, 2}, d, 0, kInf);
  for (const Vec3& d : {Vec3{0, 1, 0}, Vec3{0, 1, 0.5f}, Vec3{-0.0f, 1, -0.0f}}) r.add({2, -3, 1}, d, 0, kInf);
  r.add({-4, -4, 0}, {1, 1, 0}, 0, kInf);
  for (const Vec3& d : {Vec3{0, 1, 0}, Vec3{0, 0, 1}, Vec3{0, -1, -0.0f}}) r.add({-4, 0, 1}, d, 0, kInf);
  for (float z : {0.0f, 1.0f, 2.0f}) r.add({-3, -1, z}, {1, 0, 0}, 0, kInf);  // in the box's side plane
  return c;
}

Case sphere_case() {
  Case c;
  c.name = "closed_sphere_vertices_edges";
  std::vector<Vec3> verts;
  std::vector<std::pair<int32_t, int32_t>> edges;
  const Vec3 center{0.25f, -0.125f, 0.5f};
  add_sphere(c.scene, center, 1, 3, verts, edges);
  for (const Vec3& v : verts) c.rays.add(center, v - center, 0, kInf);  // from inside: must all hit
  c.inside_rays = c.rays.count();
  const Vec3 eyes[3] = {{3, 2, 1.5f}, {-2.5f, 0.5f, -3}, {0.25f, -0.125f, 4}};
  for (const Vec3& e : eyes) {
    for (const Vec3& v : verts) c.rays.add(e, v - e, 0, kInf);
    for (const auto& ab : edges) c.rays.add(e, (verts[size_t(ab.first)] + verts[size_t(ab.second)]) * 0.5f - e, 0, kInf);
  }
  return c;
}

Case grid_cube_case() {
  Case c;
  c.name = "closed_grid_cube_vertices_edges";
  std::vector<Vec3> verts, midpoints;
  add_grid_cube(c.scene, {-1, -1, -1}, {1, 1, 1}, 4, verts, midpoints);
  const Vec3 eyes[3] = {{0, 0, 0}, {3, 0, 0}, {2.5f, 1.5f, -3}};
  for (const Vec3& e : eyes) {
    for (const Vec3& v : verts) c.rays.add(e, v - e, 0, kInf);
    for (const Vec3& m : midpoints) c.rays.add(e, m - e, 0, kInf);  // edges shared by two triangles
    if (c.inside_rays == 0) c.inside_rays = c.rays.count();  // the first eye is the centre
  }
  return c;
}

Case grazing_case() {
  Case c;
  c.name = "grazing";
  add_quad(c.scene, {-4, -4, 0}, {4, -4, 0}, {4, 4, 0}, {-4, 4, 0});
  add_box(c.scene, {-1, -1, 0}, {1, 1, 2});
  float h = 1;
  for (int k = 1; k <= 60; ++k) {
    h *= 0.5f;  // exact powers of two
    c.rays.add({-3.5f, 0.1f, h}, {1, 0.03f, -h * 0.25f}, 0, kInf);
    c.rays.add({-3.5f, 0.3f, 1e-3f}, {1, 0.01f, -h}, 0, kInf);
    c.rays.add({-3, 0.3f, 2 + h}, {1, 0, -h * 0.25f}, 0, kInf);
    c.rays.add({-3, 0.3f, 2 - h}, {1, -0.0f, h * 0.25f}, 0, kInf);
  }
  return c;
}

Case coplanar_case() {
  Case c;
  c.name = "coplanar_overlapping";
  Scene& s = c.scene;
  const float z = 0.5f;
  const int32_t a = s.add_vertex({0, 0, z}), b = s.add_vertex({2, 0, z}), d = s.add_vertex({0, 2, z});
  s.add_triangle(a, b, d);
  s.add_triangle(a, d, b);  // reversed winding
  s.add_triangle({0, 0, z}, {2, 0, z}, {0, 2, z});  // same triangle, own vertices
  s.add_triangle({0.5f, 0.5f, z}, {2.5f, 0.5f, z}, {0.5f, 2.5f, z});
  Rng rng(7);
  for (int i = 0; i < 16; ++i) {
    auto p = [&] { return Vec3{float(rng.below(17)) * 0.125f, float(rng.below(17)) * 0.125f, z}; };
    s.add_triangle(p(), p(), p());
  }
  for (int i = 0; i <= 16; ++i)
    for (int j = 0; j <= 16; ++j) {
      const Vec3 o{i * 0.125f, j * 0.125f, 2};
      c.rays.add(o, {0, 0, -1}, 0, kInf);
      c.rays.add(o, {0.125f, -0.0625f, -1}, 0, kInf);
    }
  for (int j = 0; j <= 16; ++j) c.rays.add({-1, j * 0.125f, z}, {1, 0, 0}, 0, kInf);
  return c;
}

Case degenerate_case() {
  Case c;
  c.name = "degenerate_triangles";
  Scene& s = c.scene;
  s.add_triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0});                   // fine
  s.add_triangle({0, 0, 1}, {1, 1, 1}, {2, 2, 1});                   // collinear
  const int32_t p = s.add_vertex({0, 0, 1.5f}), q = s.add_vertex({1, 0, 1.5f});
  s.add_triangle(p, p, q);                                           // repeated index
  s.add_triangle({0.25f, 0.25f, 1.75f}, {0.25f, 0.25f, 1.75f}, {0.25f, 0.25f, 1.75f});  // a point
  s.add_triangle({kNaN, 0, 2}, {1, 0, 2}, {0, 1, 2});                // NaN vertex
  s.add_triangle({kInf, 0, 3}, {1, 0, 3}, {0, 1, 3});                // Inf vertex
  s.add_triangle({-kInf, 0, 3.5f}, {1, kInf, 3.5f}, {0, 1, 3.5f});
  s.add_triangle({3e38f, 0, 4}, {-3e38f, 1, 4}, {0, 3e38f, 4});      // area overflows
  s.add_triangle({0.25f, 0.25f, 5}, {0.25f + 1e-30f, 0.25f, 5}, {0.25f, 0.25f + 1e-30f, 5});  // tiny
  s.add_triangle({0, 0, 6}, {1, 0, 6}, {0, 1, 6});                   // fine, on top
  for (float x : {0.25f, 0.5f, 0.0f, 1.0f})
    for (float y : {0.25f, 0.5f, 0.0f}) {
      c.rays.add({x, y, 10}, {0, 0, -1}, 0, kInf);
      c.rays.add({x, y, -10}, {0, 0, 1}, 0, kInf);
    }
  for (float z : {0.0f, 1.0f, 1.5f, 1.75f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f}) c.rays.add({-1, 0.25f, z}, {1, 0, 0}, 0, kInf);
  return c;
}

Case one_plane_case() {
  Case c;
  c.name = "all_in_one_plane";
  const float y = 0.25f;
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 8; ++k) {
      const float x0 = i * 0.5f, z0 = k * 0.5f;
      add_quad(c.scene, {x0, y, z0}, {x0 + 0.5f, y, z0}, {x0 + 0.5f, y, z0 + 0.5f}, {x0, y, z0 + 0.5f});
    }
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 8; ++k) {
      const float x = i * 0.5f + 0.1875f, z = k * 0.5f + 0.3125f;
      c.rays.add({x, -1, z}, {0, 1, 0}, 0, kInf);
      c.rays.add({x, -1, z}, {0.25f, 1, -0.125f}, 0, kInf);
      c.rays.add({i * 0.5f, 2, k * 0.5f}, {0, -1, 0}, 0, kInf);  // at shared vertices
    }
  for (int k = 0; k <= 16; ++k) {
    const float z = k * 0.25f;
    c.rays.add({-1, y, z}, {1, 0, 0}, 0, kInf);
    c.rays.add({-1, y, z}, {1, 0.0f, 0.5f}, 0, kInf);
    c.rays.add({-1, y, z}, {1, -0.0f, 0.5f}, 0, kInf);
    c.rays.add({-1, y + 0x1p-20f, z}, {1, 0, 0}, 0, kInf);
  }
  return c;
}

Case identical_case() {
  Case c;
  c.name = "many_identical_triangles";
  Scene& s = c.scene;
  const int32_t a = s.add_vertex({0, 0, 0}), b = s.add_vertex({1, 0, 0}), d = s.add_vertex({0, 1, 0});
  for (int i = 0; i < 1000; ++i) s.add_triangle(a, b, d);
  for (int i = 0; i < 1000; ++i) s.add_triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  for (int i = 0; i < 500; ++i) s.add_triangle({0, 0, 1}, {1, 0, 1}, {0, 1, 1});
  for (int i = 0; i <= 8; ++i)
    for (int j = 0; j <= 8; ++j) c.rays.add({i * 0.125f, j * 0.125f, 2}, {0, 0, -1}, 0, kInf);
  return c;
}

Case empty_case() {
  Case c;
  c.name = "empty_scene";
  Rng rng(11);
  for (int i = 0; i < 64; ++i)
    c.rays.add({rng.range(-1, 1), rng.range(-1, 1), rng.range(-1, 1)},
               {rng.range(-1, 1), rng.range(-1, 1), rng.range(-1, 1)}, 0, kInf);
  return c;
}

Case bad_rays_case() {
  Case c;
  c.name = "bad_rays";
  add_room(c.scene, Transform{});
  Rays& r = c.rays;
  r.add({0, 0, 3}, {0, 0, -1}, 2, 1);                   // tmin > tmax
  r.add({3, 3, 3}, {0, 0, -1}, 3, 3);                   // tmin == tmax == t of the floor
  r.add({3, 3, 3}, {0, 0, -1}, 2.5f, 2.5f);
  r.add({3, 3, 1}, {0, 0, 0}, 0, kInf);                 // zero direction
  r.add({3, 3, 1}, {-0.0f, -0.0f, -0.0f}, 0, kInf);
  r.add({3, 3, 1}, {kNaN, 0, -1}, 0, kInf);             // NaN direction
  r.add({3, 3, 1}, {kNaN, kNaN, kNaN}, 0, kInf);
  r.add({3, 3, 1}, {kInf, 0, 0}, 0, kInf);              // Inf direction
  r.add({3, 3, 1}, {kInf, kInf, 1}, 0, kInf);
  r.add({kNaN, 3, 1}, {0, 0, -1}, 0, kInf);             // NaN origin
  r.add({kInf, 3, 1}, {-1, 0, 0}, 0, kInf);             // Inf origin
  r.add({3, 3, 1}, {0, 0, -1}, kNaN, kInf);             // NaN tmin
  r.add({3, 3, 1}, {0, 0, -1}, 0, kNaN);                // NaN tmax
  r.add({3, 3, 1}, {0, 0, 1}, -kInf, kInf);             // tmin = -inf: the floor lies behind
  r.add({3, 3, 0}, {0, 0, 1}, 0, 0);                    // on the floor, tmax = 0
  r.add({3, 3, 1}, {1e30f, 0, 0}, 0, kInf);             // huge and tiny directions
  r.add({3, 3, 1}, {1e-30f, 0, 0}, 0, kInf);
  r.add({3, 3, 1}, {1e-40f, 1e-40f, -1e-40f}, 0, kInf); // subnormal
  r.add({3, 3, 1}, {0, 0, -1}, -1, -0.5f);              // negative interval
  return c;
}

}  // namespace

// --- Scene, Rays, Rng ----------------------------------------------------------------------

int32_t Scene::add_vertex(Vec3 p) {
  vertices.insert(vertices.end(), {p.x, p.y, p.z});
  return int32_t(vertex_count() - 1);
}
void Scene::add_triangle(int32_t a, int32_t b, int32_t c) { triangles.insert(triangles.end(), {a, b, c}); }
void Scene::add_triangle(Vec3 a, Vec3 b, Vec3 c) {
  const int32_t ia = add_vertex(a), ib = add_vertex(b), ic = add_vertex(c);
  add_triangle(ia, ib, ic);
}

void Rays::add(Vec3 o, Vec3 d, float t0, float t1) {
  origins.insert(origins.end(), {o.x, o.y, o.z});
  directions.insert(directions.end(), {d.x, d.y, d.z});
  tmin.push_back(t0);
  tmax.push_back(t1);
}

uint64_t Rng::next() {
  uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
float Rng::unit() { return float(uint32_t(next() >> 40)) * 0x1p-24f; }
float Rng::range(float lo, float hi) { return lo + (hi - lo) * unit(); }
uint32_t Rng::below(uint32_t n) { return uint32_t(((next() >> 32) * uint64_t(n)) >> 32); }

std::vector<Case> hard_cases() {
  std::vector<Case> cases;
  cases.push_back(room_case("origin_on_split_plane", Transform{}));
  cases.push_back(in_plane_case());
  cases.push_back(sphere_case());
  cases.push_back(grid_cube_case());
  cases.push_back(grazing_case());
  cases.push_back(coplanar_case());
  cases.push_back(degenerate_case());
  cases.push_back(room_case("scale_1e-6", Transform{1e-6f, {0, 0, 0}}));
  cases.push_back(room_case("scale_1e6", Transform{1e6f, {0, 0, 0}}));
  cases.push_back(room_case("far_from_origin", Transform{1, {1e5f, -2e5f, 3e5f}}));
  cases.push_back(one_plane_case());
  cases.push_back(identical_case());
  cases.push_back(empty_case());
  cases.push_back(bad_rays_case());
  return cases;
}

std::vector<Case> random_cases(uint64_t seed, int scale) {
  std::vector<Case> cases;
  Rng rng(seed);

  // A soup of small random triangles in the unit cube, and random rays through it.
  Case soup;
  soup.name = "random_soup";
  for (int i = 0; i < 20000 * scale; ++i) {
    const Vec3 center{rng.unit(), rng.unit(), rng.unit()};
    auto corner = [&] { return center + Vec3{rng.range(-0.025f, 0.025f), rng.range(-0.025f, 0.025f), rng.range(-0.025f, 0.025f)}; };
    const Vec3 a = corner(), b = corner(), c = corner();
    soup.scene.add_triangle(a, b, c);
  }
  for (int i = 0; i < 50000 * scale; ++i) {
    const Vec3 o{rng.range(-0.25f, 1.25f), rng.range(-0.25f, 1.25f), rng.range(-0.25f, 1.25f)};
    const Vec3 d{rng.range(-1, 1), rng.range(-1, 1), rng.range(-1, 1)};
    soup.rays.add(o, d, 0, i % 2 ? kInf : rng.range(0, 2));
  }
  cases.push_back(soup);

  Case tweaked = soup;
  tweaked.name = "random_soup_mitsuba_costs_no_perfect_splits";
  tweaked.tweak_build = true;
  cases.push_back(tweaked);

  // Shadow segments that start on the soup's surfaces (points from exact barycentrics).
  Case surface;
  surface.name = "random_soup_surface_shadow";
  surface.scene = soup.scene;
  const Vec3 light{0.5f, 0.5f, 3};
  for (int i = 0; i < 20000 * scale; ++i) {
    const int32_t* t = &soup.scene.triangles[size_t(rng.below(uint32_t(soup.scene.triangle_count()))) * 3];
    auto vertex = [&](int32_t k) {
      const float* v = &soup.scene.vertices[size_t(k) * 3];
      return Vec3{v[0], v[1], v[2]};
    };
    const float u = float(rng.below(128)) * 0x1p-8f, v = float(rng.below(128)) * 0x1p-8f;  // u + v < 1
    const Vec3 a = vertex(t[0]), p = a + (vertex(t[1]) - a) * u + (vertex(t[2]) - a) * v;
    surface.rays.add(p, light - p, i % 2 ? 1e-4f : 0, 1);
  }
  cases.push_back(surface);

  Case shared;
  shared.name = "random_soup_shared_tmin_tmax";
  shared.scene = soup.scene;
  shared.shared_t = true;
  for (int64_t i = 0; i < 10000 * scale; ++i)
    shared.rays.add({soup.rays.origins[size_t(i) * 3], soup.rays.origins[size_t(i) * 3 + 1], soup.rays.origins[size_t(i) * 3 + 2]},
                    {soup.rays.directions[size_t(i) * 3], soup.rays.directions[size_t(i) * 3 + 1], soup.rays.directions[size_t(i) * 3 + 2]},
                    0.125f, 1.5f);
  cases.push_back(shared);

  // A height field on an exact 1/8 grid: many coincident split planes; origins on grid points
  // and direction components that are often +0 or -0.
  Case terrain;
  terrain.name = "random_terrain_exact_grid";
  const int n = 64;
  std::vector<int32_t> ids;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      ids.push_back(terrain.scene.add_vertex({i * 0.125f, j * 0.125f, float(rng.below(8)) * 0.125f}));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int32_t a = ids[size_t(j * (n + 1) + i)], b = a + 1, c = a + n + 2, d = a + n + 1;
      terrain.scene.add_triangle(a, b, c);
      terrain.scene.add_triangle(a, c, d);
    }
  auto component = [&] {
    const uint32_t k = rng.below(5);
    return k == 0 ? 0.0f : k == 1 ? -0.0f : rng.range(-1, 1);
  };
  for (int i = 0; i < 40000 * scale; ++i) {
    const Vec3 o{float(rng.below(n + 1)) * 0.125f, float(rng.below(n + 1)) * 0.125f, float(rng.below(12)) * 0.125f};
    terrain.rays.add(o, {component(), component(), component()}, 0, kInf);
  }
  cases.push_back(terrain);

  // A pinhole camera looking at a sphere standing on a floor next to a box.
  Case camera;
  camera.name = "random_camera";
  std::vector<Vec3> verts;
  std::vector<std::pair<int32_t, int32_t>> edges;
  add_sphere(camera.scene, {0, 0, 0}, 1, 5, verts, edges);
  add_quad(camera.scene, {-5, -5, -1}, {5, -5, -1}, {5, 5, -1}, {-5, 5, -1});
  add_box(camera.scene, {1.25f, -0.5f, -1}, {2.25f, 0.5f, 0.5f});
  const Vec3 eye{0.3f, -5, 1.2f};
  const Vec3 forward = normalize(Vec3{0, 0, 0} - eye);
  const Vec3 right = normalize(cross(forward, {0, 0, 1}));
  const Vec3 up = cross(right, forward);
  const int w = 160, h = 120;
  for (int py = 0; py < h; ++py)
    for (int px = 0; px < w; ++px) {
      // Jittered pixel positions from the seeded generator.
      const float x = (float(px) + rng.unit() - w * 0.5f) * (0.5f / (w * 0.5f));
      const float y = (float(py) + rng.unit() - h * 0.5f) * (0.5f / (w * 0.5f));
      camera.rays.add(eye, forward + right * x + up * y, 0, kInf);
    }
  cases.push_back(camera);
  return cases;
}

uint64_t input_digest(const Case& c) {
  uint64_t h = 0xcbf29ce484222325ull;
  auto mix = [&h](const void* data, size_t len) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < len; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  };
  mix(c.scene.vertices.data(), c.scene.vertices.size() * 4);
  mix(c.scene.triangles.data(), c.scene.triangles.size() * 4);
  mix(c.rays.origins.data(), c.rays.origins.size() * 4);
  mix(c.rays.directions.data(), c.rays.directions.size() * 4);
  mix(c.rays.tmin.data(), c.rays.tmin.size() * 4);
  mix(c.rays.tmax.data(), c.rays.tmax.size() * 4);
  const unsigned char flags[2] = {c.shared_t, c.tweak_build};
  mix(flags, 2);
  return h;
}
