# SPDX-License-Identifier: GPL-3.0-or-later
"""Single rays on which the native core once gave (or gives) a wrong answer, kept exact."""
import numpy as np

import nk_oracle
import nk_scenes
import sightline_kd as sk


def f32(*hexes):
    return np.array([[float.fromhex(h) for h in hexes]], np.float32)


def test_ta_b_far_sphere_misses_hit_beside_z_split_from_rounded_entry_point():
    """uv_sphere(32, 64) moved to (1e4, -1e4, 5e3): the ray clearly hits triangle 287 at
    t = 0.3844883 (barycentrics 0.0027, 0.0020, 0.9953; float64 and embreex agree, TA_A too).
    TA_B misses it: after crossing x = 1e4 the new entry point's z, computed as o + t d in
    float32 (ulp 4.9e-4 at 5000), is rounded onto the z split 5000.98096 (the true z there is
    about 5000.98078), so e == s, x > s sends the ray above the split only, and triangle 287,
    which touches that plane from below, is referenced below it only. (Referencing triangles
    that touch a split plane on both sides makes this pass; see the vertex-leak test.)"""
    V, T = nk_scenes.uv_sphere(32, 64)
    V = (V + np.array([1e4, -1e4, 5e3], np.float32)).astype(np.float32)
    O = f32("0x1.387efap+13", "-0x1.387f0ap+13", "0x1.388ad4p+12")
    D = f32("0x1.54dae6p-2", "0x1.9187b8p-3", "0x1.95051cp-1")
    t64, p64, ambiguous = nk_oracle.brute_force(V, T, O, D)
    assert p64[0] == 287 and not ambiguous[0]
    tree = sk.KDTree(V, T)
    assert tree.intersect(O, D, algorithm="ta_a").prim[0] == 287
    hit = tree.intersect(O, D, algorithm="ta_b")
    assert hit.prim[0] == 287
    assert abs(hit.t[0] - t64[0]) < 1e-5


def test_ta_b_leaks_through_vertex_when_entry_point_lies_on_split_plane():
    """uv_sphere(24, 48), ray from the centre (0, 0, 0) straight at vertex 147
    (0x1.ee8dd4p-2, 0x1.0907dcp-3, 0x1.bb67aep-1), d = that vertex, tmin 0.
    Of the six triangles around the vertex only 387 accepts the ray (t = 0.9999999). TA_B
    reaches the vertex as the entry point (t = 1) of a subtree whose split x = 0.482962906 is
    the vertex's x; e == s and x > s send it right only, and triangle 387 (touching the
    plane from the left, so referenced left only) is never tested: the ray leaks."""
    V, T = nk_scenes.uv_sphere(24, 48)
    O = np.zeros((1, 3), np.float32)
    D = V[147:148].copy()
    assert sk.KDTree(V, T[387:388]).intersect(O, D).prim[0] == 0
    hit = sk.KDTree(V, T).intersect(O, D, algorithm="ta_b")
    assert hit.prim[0] >= 0, "leak: the ray passes through the closed sphere at a vertex"
    assert abs(hit.t[0] - 1) < 1e-5


def test_ta_b_small_sphere_far_from_origin_misses_hit():
    """uv_sphere(8, 16) scaled by 1e-3 and moved to (1e3, 1e3, 1e3) (float32): the ray
    clearly hits triangle 113 at t = 1.3507681 (float64 oracle, not near an edge); TA_B
    misses it (3 more such rays in test_extreme_scales_and_offsets[0.001-1000-ta_b]): point
    positions o + t d round by ulp(1e3) = 6e-5, 3 % of the scene, onto split planes the
    touching triangles of which are referenced on one side only."""
    V, T = nk_scenes.uv_sphere(8, 16)
    V = (V.astype(np.float64) * 1e-3 + 1e3).astype(np.float32)
    O = f32("0x1.f40004p+9", "0x1.f40004p+9", "0x1.f3ffe6p+9")
    D = f32("-0x1.907548p-11", "-0x1.7ab168p-12", "0x1.41cd66p-11")
    t64, p64, ambiguous = nk_oracle.brute_force(V, T, O, D)
    assert p64[0] == 113 and not ambiguous[0]
    hit = sk.KDTree(V, T).intersect(O, D, algorithm="ta_b")
    assert hit.prim[0] == 113
    assert abs(hit.t[0] - t64[0]) < 1e-5 * t64[0]
