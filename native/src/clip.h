// SPDX-License-Identifier: GPL-3.0-or-later
// Bounds of the part of a triangle on one side of a split plane ("perfect splits", Havran's
// thesis; Wald and Havran 2006).
#pragma once
#include "common.h"

namespace sl {

// Perfect splits one plane at a time. A triangle that straddles a node's split plane (on
// `axis` at `split`) gets, in each child, the bounds of its part on that child's side of the
// plane: the triangle cut by that one plane (in double, rounded outward), within `*_within`,
// its bounds in the node intersected with the child's voxel. Those bounds already hold what
// the voxel's other planes cut off, one split above at a time, so cutting by the whole voxel
// (as Wald and Havran clip) gave the same trees or nearly, for far less work (bench/README.md,
// "Perfect splits one plane at a time"). The box contains the part of the triangle inside the
// child's voxel and lies within `*_within`; where the cut leaves nothing (rounding), it is
// `*_within`.
void clip_triangle_bounds_split(const float* p0, const float* p1, const float* p2, int axis, float split,
                                const Box& left_within, const Box& right_within, Box& left, Box& right);

// One child's box of clip_triangle_bounds_split: the left child's (`right` false) or the
// right child's.
Box clip_triangle_bounds_side(const float* p0, const float* p1, const float* p2, int axis, float split, bool right,
                              const Box& within);

// Triangle bounds intersected with the voxel: the conservative answer without clipping.
Box overlap_bounds(const float* p0, const float* p1, const float* p2, const Box& voxel);

// overlap_bounds for both children of a split.
void overlap_bounds_split(const float* p0, const float* p1, const float* p2, const Box& left_voxel,
                          const Box& right_voxel, Box& left, Box& right);

}  // namespace sl
