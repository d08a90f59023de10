// SPDX-License-Identifier: GPL-3.0-or-later
// Float64 check that a ray origin lies strictly inside the fuzz case's closed object
// (tetrahedron or box), far enough from every face that float32 rounding cannot move it out,
// and that the object is well-shaped enough that float32 cannot call a face degenerate.
// A ray from such an origin must hit something: a miss is a leak.
#ifndef SIGHTLINE_FUZZ_INSIDE_H
#define SIGHTLINE_FUZZ_INSIDE_H

#include "fuzz_input.h"

namespace fuzz {

bool strictly_inside_closed_object(const Case& c, const float o[3]);

}  // namespace fuzz

#endif
