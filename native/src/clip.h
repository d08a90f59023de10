// SPDX-License-Identifier: GPL-3.0-or-later
// Bounds of the part of a triangle inside a box ("perfect splits", Havran's thesis;
// Wald and Havran 2006).
#pragma once
#include "common.h"

namespace sl {

// The returned box always contains the part of the triangle inside `voxel` (it is rounded
// outward and never smaller than the exact clipped polygon), and lies inside `voxel` and
// the triangle's own bounds. If clipping finds nothing (the triangle only touches the voxel,
// or rounding), it falls back to triangle bounds intersected with the voxel.
Box clip_triangle_bounds(const float* p0, const float* p1, const float* p2, const Box& voxel);

// Both children's clip_triangle_bounds for a node split on `axis` (the voxels differ only
// there), with the same results; the planes before the split axis's are clipped once.
void clip_triangle_bounds_split(const float* p0, const float* p1, const float* p2, const Box& left_voxel,
                                const Box& right_voxel, int axis, Box& left, Box& right);

// Triangle bounds intersected with the voxel: the conservative answer without clipping.
Box overlap_bounds(const float* p0, const float* p1, const float* p2, const Box& voxel);

// overlap_bounds for both children of a split.
void overlap_bounds_split(const float* p0, const float* p1, const float* p2, const Box& left_voxel,
                          const Box& right_voxel, Box& left, Box& right);

}  // namespace sl
