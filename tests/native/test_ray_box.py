# SPDX-License-Identifier: GPL-3.0-or-later
"""Build option ray_box: a box that holds every ray segment to be traced. Triangles that cannot
meet it (their bounds miss it, or their plane leaves it on one side) are left out of the tree,
and no answer for a segment inside the box changes."""
import numpy as np
import pytest

import nk_scenes
import sightline_kd as sk

F32 = np.float32


def ground_and_boxes():
    """A 60x60 ground grid in z = 0 with the box city standing on it."""
    xs = np.linspace(-1.0, 9.0, 61)
    gx, gy = np.meshgrid(xs, xs)
    V = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    i = np.arange(60)[:, None] * 61 + np.arange(60)[None, :]
    i = i.ravel()
    T = np.concatenate([np.column_stack([i, i + 1, i + 62]), np.column_stack([i, i + 62, i + 61])])
    Vb, Tb = nk_scenes.boxes_mesh(nk_scenes.box_city_boxes(8)[1:])
    return np.concatenate([V, Vb]).astype(F32), np.concatenate([T, Tb + len(V)]).astype(np.int32), len(T)


def segments_from_above_ground(n=20000, seed=4):
    rng = np.random.default_rng(seed)
    O = np.column_stack([rng.uniform(-0.9, 8.9, n), rng.uniform(-0.9, 8.9, n), rng.uniform(1e-3, 0.5, n)])
    L = np.column_stack([rng.uniform(0, 8, n), rng.uniform(0, 8, n), np.full(n, 12.0)])
    return O.astype(F32), (L - O).astype(F32)


def box_of(O, D, tmax=1.0):
    ends = O.astype(np.float64) + tmax * D.astype(np.float64)
    return np.minimum(O.min(0), ends.min(0)), np.maximum(O.max(0), ends.max(0))


def test_the_ground_under_upward_segments_is_left_out_and_nothing_changes():
    V, T, ground = ground_and_boxes()
    O, D = segments_from_above_ground()
    full = sk.KDTree(V, T)
    lean = sk.KDTree(V, T, ray_box=box_of(O, D))
    in_ground_plane = int(np.all(V[T][:, :, 2] == 0, axis=1).sum())  # the ground and the buildings' floors
    assert in_ground_plane > ground
    assert lean.stats["culled_triangles"] == in_ground_plane  # those, and no other face
    assert full.stats["culled_triangles"] == 0
    assert np.array_equal(full.occluded(O, D, tmax=1.0), lean.occluded(O, D, tmax=1.0))
    a, b = full.intersect(O, D, tmax=1.0), lean.intersect(O, D, tmax=1.0)
    assert 0.05 < a.hit.mean() < 0.95
    assert np.array_equal(a.hit, b.hit) and np.array_equal(a.t, b.t) and np.array_equal(a.prim, b.prim)


def test_segments_that_touch_the_ground_keep_it():
    V, T, ground = ground_and_boxes()
    O, D = segments_from_above_ground()
    O[:10, 2] = 0.0  # ten origins lie in the ground's plane: the box reaches it
    lean = sk.KDTree(V, T, ray_box=box_of(O, D))
    assert lean.stats["culled_triangles"] == 0
    down = O.copy()
    down[:, 2] = 2.0
    Dd = np.array([0.0, 0.0, -3.0], F32) + np.zeros_like(O)  # segments that pierce the ground
    lean = sk.KDTree(V, T, ray_box=box_of(down, Dd))
    assert lean.stats["culled_triangles"] < ground // 10
    assert np.array_equal(sk.KDTree(V, T).occluded(down, Dd, tmax=1.0), lean.occluded(down, Dd, tmax=1.0))


def test_a_small_box_keeps_only_what_overlaps_it():
    V, T = nk_scenes.uv_sphere(48, 96)
    lo, hi = np.array([0.5, -0.2, -0.2]), np.array([1.2, 0.2, 0.2])
    tree = sk.KDTree(V, T, ray_box=(lo, hi))
    kept = len(T) - tree.stats["culled_triangles"]
    tlo, thi = V[T].min(axis=1), V[T].max(axis=1)
    overlap = np.all((tlo <= hi) & (thi >= lo), axis=1).sum()
    assert 0 < kept <= overlap
    rng = np.random.default_rng(1)
    O = (lo + rng.random((5000, 3)) * (hi - lo)).astype(F32)
    G = (lo + rng.random((5000, 3)) * (hi - lo)).astype(F32)
    D = (G - O).astype(F32)
    full = sk.KDTree(V, T)
    assert np.array_equal(full.occluded(O, D, tmax=1.0), tree.occluded(O, D, tmax=1.0))
    a, b = full.intersect(O, D, tmax=1.0), tree.intersect(O, D, tmax=1.0)
    assert a.hit.any() and np.array_equal(a.t, b.t)


@pytest.mark.parametrize("bad, error", [
    (((0, 0, np.nan), (1, 1, 1)), ValueError),
    (((0, 0, 0), (1, 1, np.inf)), ValueError),
    (((2, 0, 0), (1, 1, 1)), ValueError),
    (((0, 0, 0), (1e39, 1, 1)), ValueError),
    (((0, 0), (1, 1)), TypeError),
    ("everywhere", TypeError),
])
def test_bad_ray_box_is_refused(bad, error):
    V, T = nk_scenes.uv_sphere(8, 16)
    with pytest.raises(error, match="ray_box"):
        sk.KDTree(V, T, ray_box=bad)
