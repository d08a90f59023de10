# SPDX-License-Identifier: GPL-3.0-or-later
"""Inputs the fuzzer (native/fuzz) found, replayed through the Python API.

Each test states the bug it pinned and where it was fixed; they stay as regression tests.
Float literals are the fuzzer's float32 values, exactly.
"""
import numpy as np

import sightline_kd as sk


def box_and_fan(top):
    """The fuzzer's box-and-fan scene (mode 2 at scale 1e-6) that several findings share: a box
    from z = -1.35e-5 to `top`, 4e-6 wide in x and from -4e-6 to the denormal 9.24e-38 in y
    (vertices 0 to 7), and four copies of one point (vertices 8 to 11) for a fan of triangles."""
    b, h = 3.99999999e-06, 9.24103648e-38
    bottom, fan = -1.35e-05, 6.24999984e-07
    return np.array([[b, -b, top], [0, -b, top], [b, h, top], [0, h, top],
                     [b, -b, bottom], [0, -b, bottom], [b, h, bottom], [0, h, bottom]]
                    + [[fan, fan, fan]] * 4, np.float32)


def assert_hit_at_t(tree, origin, direction, t, tolerance, **bounds):
    """The one ray hits at t, within tolerance, with TA_B, TA_B one ray at a time and TA_A."""
    for algorithm in ("ta_b", "ta_b_single", "ta_a"):
        hits = tree.intersect(origin, direction, algorithm=algorithm, **bounds)
        assert hits.hit[0] and abs(hits.t[0] - t) < tolerance, (algorithm, hits.t, hits.prim)


def test_overflowing_t_is_not_a_hit_for_occluded_only():
    # A tetrahedron with one vertex at x = -1.7e38 and a ray with a tiny direction: the true
    # hit on triangle 3 is at t = 1.0423 (float64). The watertight test computed
    # Az = sz * (p.x - o.x) = 2.1e5 * 1.7e38, which overflows float32, so T and t came out +inf;
    # "t <= tmax" accepted t = inf for tmax = inf, so occluded() said blocked while intersect(),
    # which keeps only hits closer than +inf, said miss. Fixed on main by 3cd302b (t from the
    # triangle's plane in double); kept as a regression test. The same mismatch remains
    # possible where the true t exceeds FLT_MAX (the float t is then inf).
    vertices = np.array([[-9.99999997e-07, 3.00000011e-06, -1.40000002e-05],
                         [-1.40000002e-05, -1.28749998e-05, -1.35e-05],
                         [-1.70143617e+38, 1.84028323e-40, -1.3375e-05],
                         [9.99999997e-07, 4.99999999e-07, -1.40000002e-05]], np.float32)
    triangles = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]], np.int32)
    origin = np.array([[-7.25000018e-06, -1.32499999e-05, -1.31249999e-05]], np.float32)
    direction = np.array([[-4.71078465e-06, 2.86519662e-06, -4.53431312e-07]], np.float32)
    tree = sk.KDTree(vertices, triangles, threads=1)
    for algorithm in ("ta_b", "ta_a"):
        hits = tree.intersect(origin, direction, algorithm=algorithm)
        blocked = tree.occluded(origin, direction, algorithm=algorithm)
        assert bool(hits.hit[0]) == bool(blocked[0]), (algorithm, hits.t, hits.prim, blocked)


def test_clipping_a_triangle_with_a_far_vertex_keeps_all_of_it():
    # A tetrahedron with far-out vertices (x = 3.3e24 and -1.75e38) next to features of 1e-5.
    # The ray hits triangle 1 at t = 3.2286e-8, well inside it (float64), at x = 1.55e-6.
    # With perfect splits the builder clips triangle 1 by each split plane (clip.cpp), and
    # computes a clipped corner as a + s * (b - a) from whichever endpoint comes first;
    # from the far endpoint (|a| = 3.3e24, s close to 1) the result has an absolute error of
    # about 1e-16 * |a|, far beyond the 1e-12 * |result| widening, so the clipped box ends at
    # x <= 0. The tree then splits at x = 0 with triangle 1 on the left only, and the ray meets
    # an empty leaf: a lost hit (perfect_splits=False finds it). Fixed in 0cac392 (the
    # widening scales with the triangle's magnitude).
    vertices = np.array([[-1.99999999e-06, -1.50000005e-06, -1.40000002e-05],
                         [3.25611089e+24, -2.19029246e+24, -1.40000002e-05],
                         [-1.75473632e+38, -1.35e-05, -1.36250001e-05],
                         [-9.37500045e-06, -1.31249999e-05, -1.38750001e-05]], np.float32)
    triangles = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]], np.int32)
    origin = np.array([[1.99999999e-06, -9.87499971e-06, -1.35e-05]], np.float32)
    direction = np.array([[-13.875, -11.875, -14]], np.float32)
    options = dict(threads=1, intersection_cost=15.0, empty_bonus=0.0)
    reference = sk.KDTree(vertices, triangles, perfect_splits=False, **options).intersect(origin, direction)
    assert reference.prim[0] == 1 and abs(reference.t[0] - 3.22857067e-08) < 1e-12
    tree = sk.KDTree(vertices, triangles, **options)
    for algorithm in ("ta_b", "ta_a"):
        hits = tree.intersect(origin, direction, algorithm=algorithm)
        assert hits.prim[0] == 1, (algorithm, hits.t, hits.prim)
        assert tree.occluded(origin, direction, algorithm=algorithm)[0], algorithm


def test_t_of_a_sliver_with_a_far_vertex():
    # One triangle, two corners near the origin and one at (-14, -1e34, 1.6e34); the ray from
    # (-13, -14, -14) along (14, 14, 14) crosses it well inside (exact rational arithmetic:
    # t = 0.998264846, u = 0.97571, v = 0.02429). The watertight edge test accepts it, but t
    # comes out 0: since 3cd302b t is taken from the plane n = e1 x e2 in double, and with
    # edges of 1e34 the small side (0.5, 13.75) is below double's resolution, so n, and t with
    # it, is noise. The paper's t = (U Az + V Bz + W Cz) / det weights the far corner by its tiny
    # barycentric and stays accurate here (the fuzzer's float64 model of it: t = 0.998 +- 4e-5).
    # Fixed in 0cac392 (the normal from the two shorter edges).
    vertices = np.array([[-14, -1.00183993e+34, 1.63076911e+34], [1, 0.5, 0],
                         [3.00000065e-39, -13.25, -13.75]], np.float32)
    tree = sk.KDTree(vertices, np.array([[0, 1, 2]], np.int32), threads=1)
    origin = np.array([[-13, -14, -14]], np.float32)
    for scale, expected in ((14.0, 0.998264846531689), (1.0, 14 * 0.998264846531689)):
        hits = tree.intersect(origin, np.full((1, 3), scale, np.float32))
        assert hits.prim[0] == 0
        assert abs(hits.t[0] - expected) < 1e-4 * expected, (scale, hits.t[0], expected)


def test_ray_from_a_split_plane_with_a_tiny_drift_hits_the_face_beside_it():
    # Open on main after 0cac392. A box x in [-4, 0], y in [-1e6, -13.625], z in [1.2e-7, 4]
    # (12 triangles) and one more triangle (1, 0, -13.625)-(0, -1e6, 4)-(-4, -13.625, 4). The
    # ray starts at (0, 0.625, 0.625), in the plane x = 0 of the box's side (a split plane),
    # and runs along -y with a drift of 2.2e-9 in -x and 3.4e-9 in +z. It meets the face
    # y = -13.625 at t = 11.8886, x = -2.6e-8: inside the face (the watertight test alone
    # accepts it; the fuzzer found it with y = -2.6e36 and a drift of 1e-36). TA_B misses, with
    # and without perfect splits; a depth-1 tree finds it, and so does a box only 100 long.
    # Cause (traverse.h, ta_b_walk): a point's rounding box uses err = kPointError * (max|o| +
    # |t| max|d|) on every moving axis, so the exit point (t = 8.3e5) gets an x box about +-1
    # wide around x = -1.8e-3. At the root's x split 0.227 that box straddles the plane while
    # the entry is left of it, so the walk takes "left to right" (left_first) although d.x < 0;
    # the crossing t = 0.227 / d.x = -1e8 is clamped to the entry's t, the left child gets an
    # empty segment, and the whole segment goes to the empty right leaf. Per-axis errors
    # (|t| |d[k]|), or taking the side from the sign of d[k] when the clamped t falls off the
    # segment, would keep it.
    far = -1e6
    vertices = np.array([[-4, -13.625, 4], [0, -13.625, 4], [-4, far, 4], [0, far, 4],
                         [-4, -13.625, 1.17339333e-07], [0, -13.625, 1.17339333e-07], [-4, far, 1.17339333e-07],
                         [0, far, 1.17339333e-07], [-13.125, 0, -6.125], [0, 0, 4], [1, 0, -13.625]], np.float32)
    triangles = np.array([[0, 2, 1], [2, 3, 1], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [6, 7, 3],
                          [0, 4, 2], [4, 6, 2], [1, 3, 5], [3, 7, 5], [10, 3, 0]], np.int32)
    origin = np.array([[0, 0.625, 0.625]], np.float32)
    direction = np.array([[-2.16470575e-9, -1.19863043, 3.375e-9]], np.float32)
    assert sk.KDTree(vertices, triangles, max_depth=1).intersect(origin, direction).prim[0] == 5
    for options in ({}, {"perfect_splits": False}):
        tree = sk.KDTree(vertices, triangles, threads=1, **options)
        hits = tree.intersect(origin, direction, algorithm="ta_b")
        assert hits.prim[0] == 5 and abs(hits.t[0] - 11.8885679) < 1e-5, (options, hits.t, hits.prim)
        assert tree.occluded(origin, direction, algorithm="ta_b")[0], options


def test_t_from_the_plane_through_the_corner_nearest_the_origin():
    # A box of 4e-6 and a fan of triangles on vertices 8 to 11 (four copies of one point); the
    # ray is aimed exactly at vertex 3 (t = 1) and runs within 5e-29 of triangle 44's plane.
    # t came from that plane in double through corner 8, 6e-7 from the origin: base - origin
    # lost the 5e-29 offset, and t came out 0, a hit at the origin. The plane now goes through
    # the corner nearest the origin (vertex 3, where base - origin is exact). Found by
    # make fuzz-ci (corpus unit regress-t-plane-through-nearest-corner); fixed with this test.
    vertices = box_and_fan(top=1.24999997e-06)
    triangles = np.array([
        [0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [6, 7, 3], [0, 4, 2],
        [4, 6, 2], [1, 3, 5], [3, 7, 5], [9, 11, 8], [8, 8, 8], [8, 8, 8], [7, 2, 8], [8, 8, 11], [0, 11, 11],
        [11, 4, 0], [11, 0, 0], [8, 4, 6], [0, 0, 6], [3, 3, 8], [0, 1, 0], [6, 6, 8], [0, 0, 6], [7, 7, 8],
        [3, 9, 9], [9, 9, 9], [9, 9, 9], [11, 8, 8], [8, 8, 8], [8, 8, 7], [2, 8, 8], [8, 11, 0], [11, 11, 11],
        [4, 0, 11], [0, 0, 8], [4, 6, 0], [0, 6, 3], [3, 8, 0], [1, 0, 6], [6, 8, 0], [0, 6, 7], [7, 8, 3],
        [3, 8, 4], [4, 3, 3], [3, 3, 3], [3, 3, 3]], np.int32)
    origin = np.array([[-4.73324217e-29, 0, 9.99999997e-07]], np.float32)
    direction = np.array([[4.73324217e-29, 9.24103648e-38, 2.49999971e-07]], np.float32)
    options = dict(threads=1, intersection_cost=15.0, empty_bonus=0.9, max_depth=100)
    tree = sk.KDTree(vertices, triangles, **options)
    assert_hit_at_t(tree, origin, direction, 1.0, 1e-4)


def test_t_when_base_minus_origin_loses_the_offset_in_double():
    # The scene of the test above, another ray aimed at vertex 3 (t = 1) from 5e-29 beside
    # triangle 44's plane. The corner nearest the origin is now vertex 8 (6.25e-7 away against
    # vertex 3's 7.75e-6), and 6.25e-7 + 4.7e-29 in double is 6.25e-7: num = n . (base - o)
    # came out 0, so t = 0. Since then a dot product that cancels to within 2^-26 of its terms
    # is redone in twice double's precision with base - o exact (triangle.h, compensated.h).
    # Found by make fuzz with seed 12 (corpus unit regress-t-base-offset-below-double).
    vertices = box_and_fan(top=-6.75000001e-06)
    triangles = np.array([[7, 8, 3]], np.int32)  # triangle 44 alone
    origin = np.array([[-4.73324217e-29, 0, 9.99999997e-07]], np.float32)
    direction = np.array([[4.73324217e-29, 9.24103648e-38, -7.7499999e-06]], np.float32)
    tree = sk.KDTree(vertices, triangles, threads=1)
    assert_hit_at_t(tree, origin, direction, 1.0, 1e-4)


def test_t_of_a_sliver_whose_normal_cancels_in_double():
    # A tetrahedron with corners at (1e22, 4e24, 1e5), (1e5, 1e5, 4e34) and near (1e5, 1e5, 1e5);
    # the ray from near (0, 0, 1e5) is aimed at the 4e34 corner (exact rational t = 1). The
    # plane's normal came from the two edges at the 4e24 corner, and n.z, a difference of two
    # products of 4e46, kept none of its true 5.2e25: against d.z = 4e34 that moved t to
    # 0.99988. The normal is now recomputed from exact edges in twice double's precision when
    # its rounding could move num or den by 2^-26. (Found by make fuzz with seed 11, corpus
    # unit regress-t-normal-cancels-far-sliver.)
    vertices = np.array([[9.51851882e+21, 4.23836312e+24, 99998], [99999, 100003, 4.03981033e+34],
                         [-4.03981033e+34, -4.03981033e+34, -4.03981033e+34], [99986.75, 100004.125, 100007.5]],
                        np.float32)
    triangles = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]], np.int32)
    origin = np.array([[2.35128494e-38, 7.60017383e-06, 99986]], np.float32)
    direction = np.array([[99999, 100003, 4.03981033e+34]], np.float32)
    options = dict(threads=1, intersection_cost=1000.0, empty_bonus=0.5, max_leaf_size=8, max_depth=100)
    tree = sk.KDTree(vertices, triangles, **options)
    assert_hit_at_t(tree, origin, direction, 1.0, 1e-5, tmin=1e-30, tmax=1.00000002e+30)


def test_t_of_a_sliver_with_a_corner_at_5e19():
    # A tetrahedron with corners near 1e-6, at 5e19 and at 1e6; the ray from y = 2e17 meets
    # the face (0, 1, 2) at t = 0.999999837 (oracle margin 1.1e-4) but got 0.999627 with the
    # normal in plain double. Filed as an open finding (native/fuzz/open); it has passed since
    # 65ca2ee, whose nearest corner (from the float offsets) gives a better-placed plane, which
    # was noticed only now. Kept as a regression test with the two findings above.
    vertices = np.array([[-1.99999999e-06, -1.50000005e-06, -1.40000002e-05], [3.00000011e-06, 4.98638507e+19, -9.99999997e-07],
                         [1000000, 1000000, 1000000], [-1.40000002e-05, -1.9210229e-09, 8.12500002e-06]], np.float32)
    triangles = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]], np.int32)
    origin = np.array([[-2.3098039e-06, 1.95544518e+17, -1.33416661e-05]], np.float32)
    direction = np.array([[1.5598041e-06, 1.22704189e+19, 2.59166609e-06]], np.float32)
    options = dict(threads=1, intersection_cost=15.0, empty_bonus=0.0, max_leaf_size=1)
    tree = sk.KDTree(vertices, triangles, **options)
    assert_hit_at_t(tree, origin, direction, 0.999999837, 1e-6)


def test_t_when_the_normal_rounded_to_double_cancels_against_a_far_base():
    # One corner at (-1e30, -1e30, -1e30), the other two near the origin but 5e17 apart in x;
    # the ray from (-1e30, -14, -14) along (1e30, 14, 15) meets the triangle at t = 1. All three
    # corners are 1e30 from the origin, so the plane went through the far one: base - o is
    # (0, -1e30, -1e30) and num = n . (base - o) is the difference of n.y and n.z, 5e47 each,
    # times 1e30. With n rounded to double that difference is noise: t = 0, even on the
    # careful path of the two tests above; it now keeps n as hi + lo. (make fuzz, seed 21;
    # corpus unit regress-t-normal-rounded-far-base.)
    vertices = np.array([[-1.00000002e+30, -1.00000002e+30, -1.00000002e+30], [-4.97338659e+17, 13.5, 13.5],
                         [-13.25, -9.875, 8.76695772e-10]], np.float32)
    tree = sk.KDTree(vertices, np.array([[0, 1, 2]], np.int32), threads=1)
    origin = np.array([[-1.00000002e+30, -14, -14]], np.float32)
    direction = np.array([[1.00000002e+30, 14, 15]], np.float32)
    assert_hit_at_t(tree, origin, direction, 1.0, 1e-4)


def test_a_plane_met_beyond_float_range_is_no_hit_for_either_query():
    # Two corners at 1e30, one at (-14, -14, -14); the ray along (-2.7e28, -2.7e28, -0.14) is
    # accepted by the float edge test in numeric trouble, but the triangle's plane is met at
    # user t = 2.5e29, a point at 7e57, far outside it (exact rational arithmetic: a miss).
    # In the ray's scaled units that t is 5.4e38 and became +inf as a float: sl_occluded
    # counted it (inf <= tmax) and sl_intersect did not. A true hit's scaled t is below 2^66;
    # beyond that the test now rejects, for both. (make fuzz, seed 31; corpus unit
    # regress-scaled-t-beyond-float.)
    vertices = np.array([[-14, -4.125, -1.00000002e+30], [-1.00000002e+30, -1.00000002e+30, -0.875], [-14, -14, -14]],
                        np.float32)
    tree = sk.KDTree(vertices, np.array([[0, 1, 2]], np.int32), threads=1)
    origin = np.array([[-14, -12.75, -13.5]], np.float32)
    direction = np.array([[-2.74509818e+28, -2.74509818e+28, -0.139705658]], np.float32)
    for algorithm in ("ta_b", "ta_b_single", "ta_a"):
        hits = tree.intersect(origin, direction, algorithm=algorithm)
        occluded = tree.occluded(origin, direction, algorithm=algorithm)
        assert not hits.hit[0] and not occluded[0], (algorithm, hits.t, occluded)


def test_crossings_whose_t_underflows_do_not_skip_the_cell_between_them():
    # The box-and-fan scene again; the ray starts 2.4e-38 from the box's face x = 0 and 9e-38
    # from its face y = h, with tmin = -1, and meets triangle 7 (in y = h) at t = -6.8e-39. In
    # the ray's scaled units both plane crossings underflowed to t = -0, so TA_B's points sat
    # at the origin with boxes of no width, the cell between the two planes looked empty, and
    # the answer was triangle 48 at t = 2.3e-8 (TA_A found triangle 7). An underflowing t is
    # off by up to 2^-150 absolute: that floor is now part of every point's rounding box
    # (setup_ray). Found by make fuzz, seed 61 (corpus unit regress-underflowing-t-skips-a-cell);
    # older than this session's changes.
    vertices = box_and_fan(top=1.24999997e-06)
    triangles = np.array([
        [0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [6, 7, 3], [0, 4, 2],
        [4, 6, 2], [1, 3, 5], [3, 7, 5], [9, 11, 8], [8, 8, 8], [8, 8, 8], [3, 5, 7], [2, 8, 8], [8, 11, 0],
        [11, 11, 11], [4, 0, 11], [0, 0, 8], [4, 6, 0], [0, 6, 5], [3, 3, 8], [0, 1, 0], [6, 6, 8], [0, 0, 6],
        [7, 7, 8], [3, 9, 9], [9, 9, 9], [9, 9, 9], [11, 8, 8], [8, 8, 8], [8, 2, 7], [8, 8, 8], [8, 11, 0],
        [6, 1, 4], [0, 8, 2], [4, 11, 4], [0, 11, 1], [4, 3, 4], [9, 9, 9], [9, 9, 9], [9, 9, 9], [9, 9, 9],
        [9, 9, 11], [8, 8, 8], [8, 8, 8], [8, 3, 5]], np.int32)
    origin = np.array([[2.35098856e-38, 0, 0]], np.float32)
    direction = np.array([[1, -13.625, 8.76695772e-10]], np.float32)
    tree = sk.KDTree(vertices, triangles, threads=1, intersection_cost=15.0, empty_bonus=0.9, max_depth=100)
    for algorithm in ("ta_b", "ta_b_single", "ta_a"):
        hits = tree.intersect(origin, direction, tmin=-1.0, algorithm=algorithm)
        assert hits.prim[0] == 7 and abs(hits.t[0] + 6.782412e-39) < 1e-43, (algorithm, hits.t, hits.prim)


def test_t_where_twice_double_precision_still_cancels():
    # Corners at (-1e30, -1e30, -1e30), (-1e30, -0.875, 9e-39) and (-1.016e31, -13.125, -3);
    # the ray from (12.625, 1, 12.625) along (-1.016e31, -14.125, -15.625) runs nearly in the
    # triangle's plane and reaches its third corner at t = 1 (exact rational arithmetic).
    # n . (base - o) sums terms of 1e91 down to about 1e61: 30 digits of cancellation, more
    # than twice double's precision holds, so the compensated careful path gave t = 0.99991,
    # outside the oracle's bound. Where the compensated terms could still be off by 2^-26 of
    # themselves, num and den are now summed exactly (native/src/expansion.h). Older than this
    # session's code: found by make test's fuzz-ci once other changes moved its path (corpus
    # unit regress-t-twice-double-cancels).
    vertices = np.array([[-1.00000002e+30, -1.00000002e+30, -1.00000002e+30], [-1.00000002e+30, -0.875, 8.87360341e-39],
                         [-1.01625532e+31, -13.125, -3]], np.float32)
    tree = sk.KDTree(vertices, np.array([[0, 1, 2]], np.int32), threads=1)
    origin = np.array([[12.625, 1, 12.625]], np.float32)
    direction = np.array([[-1.01625532e+31, -14.125, -15.625]], np.float32)
    assert_hit_at_t(tree, origin, direction, 1.0, 1e-6)


def test_exact_edges_bound_a_denormal_slope():
    # A tetrahedron 1e-5 across and a ray to it from y = -6.7e35: the direction's x and z are
    # 8e-42 of its y, so the shear's slopes sx, sy are denormal floats, rounded by 2^-150
    # absolutely, not by 2^-24 of themselves. The first form of exact edges' error bound took
    # the relative rounding only, so an edge function off by 5e-4 of itself looked sure, and the
    # ray hit triangle 1, which it passes by in exact arithmetic. Fixed before exact edges
    # landed (the bound counts 2^-126 |az| besides |sx az|); found by `make fuzz`.
    vertices = np.array([[-1.99999999e-06, -1.99999999e-06, -1.99999999e-06],
                         [3.00000011e-06, -9.99999997e-07, -1.50000005e-06],
                         [-1.40000002e-05, 3.00000011e-06, -4.99999999e-07],
                         [-4.99999999e-07, -9.99999997e-07, 3.00000011e-06]], np.float32)
    triangles = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]], np.int32)
    origin = np.array([[-6.75000001e-06, -6.69847414e+35, -1.35e-05]], np.float32)
    direction = np.array([[5.43823535e-06, 6.69847414e+35, 1.37941179e-05]], np.float32)
    tree = sk.KDTree(vertices, triangles, threads=1, exact_edges=True)
    for algorithm in ("ta_b", "ta_b_single", "ta_a"):
        hits = tree.intersect(origin, direction, tmin=9.99999975e-05, tmax=1.00000002e+30, algorithm=algorithm)
        # exact arithmetic: triangles 2 and 3 at t = 1 (their shared edge), 0 and 1 missed
        assert hits.prim[0] in (2, 3) and abs(hits.t[0] - 1.0) < 1e-6, (algorithm, hits.prim, hits.t)
