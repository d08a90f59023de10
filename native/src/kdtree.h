// SPDX-License-Identifier: GPL-3.0-or-later
// The kd-tree: node layout, leaf lists and the geometry it was built over.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <vector>

#include "common.h"
#include "sightline_kd.h"

namespace sl {

// One node in 8 bytes, in the spirit of pbrt's KdAccelNode.
//
//   bits & 3        0, 1, 2: inner node splitting axis x, y, z;  3: leaf
//   bits >> 2       inner: index of the above (right) child; the below (left) child is the
//                   next node in the array, except with the value 1 (no child can be the
//                   root): then the left child is the empty leaf and the right child is the
//                   next node.  leaf: number of triangles
//   word            inner: split position (float);  leaf with one triangle: the triangle id;
//                   other leaves: offset of its list in Tree::leaf_prims
//
// nodes[0] is an empty leaf that every empty child is (an SAH tree with an empty bonus has
// as many empty leaves as full ones, 8 bytes each), so an empty right child is index 0 and
// costs nothing to read; nodes[1] is the root.
// Children of an inner node cover [lo, split] (left) and [split, hi] (right) on its axis.
// Only triangles crossing the split plane are referenced by both children; see build.cpp for
// where triangles touching or lying in the plane go, and traverse.h for why that is exact.
struct KdNode {
  union {
    float split;
    uint32_t word;
  };
  uint32_t bits;

  static constexpr uint32_t kLeaf = 3;
  static constexpr uint32_t kMaxCount = (1u << 30) - 1;

  static constexpr uint32_t kEmptyChild = 0;  // above-child value: the right child is empty (nodes[0])
  static constexpr uint32_t kLeftEmpty = 1;   // above-child value: the left child is empty, the right one next

  bool is_leaf() const { return (bits & 3u) == kLeaf; }
  bool is_empty_leaf() const { return bits == kLeaf; }  // a leaf of no triangles
  int axis() const { return int(bits & 3u); }
  uint32_t prim_count() const { return bits >> 2; }
  uint32_t above_field() const { return bits >> 2; }  // the stored value, kLeftEmpty included
  // The children of this inner node, an element of `nodes` (nodes[0] is the empty leaf).
  const KdNode* below(const KdNode* nodes) const { return above_field() == kLeftEmpty ? nodes : this + 1; }
  const KdNode* above(const KdNode* nodes) const { return above_field() == kLeftEmpty ? this + 1 : nodes + above_field(); }
  static KdNode inner(int axis, float split_pos) {
    KdNode n;
    n.split = split_pos;
    n.bits = uint32_t(axis);
    return n;
  }
  void set_above_child(uint32_t index) { bits = (bits & 3u) | (index << 2); }
  static KdNode leaf(uint32_t count, uint32_t word_value) {
    KdNode n;
    n.word = word_value;
    n.bits = kLeaf | (count << 2);
    return n;
  }
};
static_assert(sizeof(KdNode) == 8, "KdNode must stay 8 bytes");

// Triangles of one leaf: a pointer to `count` ids (a single id is kept inside the node).
struct LeafList {
  const uint32_t* ids;
  uint32_t count;
};

// A triangle's three corners in 8 bytes: the index of the first in Tree::vertices, and the
// other two as steps from it.
struct TriangleCorners {
  int32_t first;
  int16_t step[2];
};
static_assert(sizeof(TriangleCorners) == 8, "TriangleCorners must stay 8 bytes");

// Whether triangle a comes before triangle b (tree ids, a, b >= 0) in the caller's numbering:
// the order of a leaf's list (build.cpp) and of ties between hits at one t (ClosestHit).
struct CallerOrder {
  const int32_t* ids = nullptr;  // Tree::input_id, or null where the tree keeps the caller's order
  bool operator()(int32_t a, int32_t b) const { return ids ? ids[a] < ids[b] : a < b; }
};

struct Tree {
  static constexpr uint32_t kRoot = 1;

  std::vector<KdNode> nodes;        // nodes[0]: the empty leaf, nodes[1]: the root (kdtree.h)
  std::vector<uint32_t> leaf_prims; // leaf triangle lists
  // The geometry, indexed (geometry.cpp): each vertex some triangle uses, once (x, y, z
  // floats), in the order the triangles first use them, and each triangle's corners in that
  // (TriangleCorners). The triangles are in the caller's order, or in a spatial order where the
  // caller's would leave many corners far apart (input_id). In that order a triangle's corners lie within a 16-bit step of each other
  // on every bench scene, and on all but 1.3 % of a Suzanne subdivided to 1.0M triangles by
  // Blender (12 % in Blender's own vertex order); a triangle whose corners do not gets three
  // vertices of its own at the end (the same coordinates, so the same answers), and the leaf
  // test reads every triangle alike, without a branch. A copy of the
  // corners per triangle (36 bytes) would save the leaf test one dependent load: 1 to 5 % of a
  // ray's instructions (callgrind) and about 3 % of its time (an in-process A/B), against 22
  // bytes per triangle more on a closed mesh (two triangles per vertex).
  std::vector<float> vertices;     // and one float of padding (leaf_filter.h)
  std::vector<TriangleCorners> corners;
  // The caller's id of each triangle where the tree keeps them in a spatial order of its own
  // (geometry.cpp: only where the caller's order scatters them); empty where it keeps the
  // caller's order. Every other array here, the leaf lists included, is in the tree's order;
  // the answers give the caller's ids, and ties between hits go by them too (ClosestHit).
  std::vector<int32_t> input_id;
  Box bounds;                       // of the non-degenerate triangles
  Box4 bounds4;                     // the same, for clip_to_box
  SlBuildOptions options;
  SlTreeStats stats;

  LeafList leaf_list(const KdNode& node) const {
    uint32_t n = node.prim_count();
    if (n == 1) return {&node.word, 1};
    return {leaf_prims.data() + (n ? node.word : 0), n};
  }
  size_t triangle_count() const { return corners.size(); }
  int32_t caller_id(int32_t id) const { return input_id.empty() || id < 0 ? id : input_id[size_t(id)]; }
  CallerOrder caller_order() const { return {input_id.empty() ? nullptr : input_id.data()}; }
  const float* vertex(int32_t triangle, int corner) const {
    const TriangleCorners& c = corners[size_t(triangle)];
    return vertices.data() + 3 * (ptrdiff_t(c.first) + (corner == 0 ? 0 : c.step[corner - 1]));
  }
  // The vertices', corners' and caller's ids' bytes (the one float of padding left out).
  size_t geometry_bytes() const {
    return vertices.size() / 3 * 3 * sizeof(float) + corners.size() * sizeof(TriangleCorners) +
           input_id.size() * sizeof(int32_t);
  }
};

// Fills tree.vertices and tree.corners from the caller's arrays (indices already checked to
// lie in [0, vertex_count)); vertices no triangle uses are left out (geometry.cpp).
void set_geometry(Tree& tree, const float* vertices, int64_t vertex_count, const int32_t* triangles,
                  int64_t triangle_count);

// True when the options give a ray box (min <= max on every axis).
inline bool ray_box_given(const SlBuildOptions& o) {
  return o.ray_box_min[0] <= o.ray_box_max[0] && o.ray_box_min[1] <= o.ray_box_max[1] &&
         o.ray_box_min[2] <= o.ray_box_max[2];
}

// Thrown by build_tree when SlProgress::cancel is set.
struct BuildCancelled : std::exception {
  const char* what() const noexcept override { return "build cancelled"; }
};

// Builds `tree` (nodes, leaf lists, stats) over its geometry (set_geometry).
// Throws std::bad_alloc on memory exhaustion; the C ABI turns that into a status.
void build_tree(Tree& tree, SlProgress* progress);

}  // namespace sl
