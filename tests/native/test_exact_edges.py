# SPDX-License-Identifier: GPL-3.0-or-later
"""The build option exact_edges: hit or miss as exact arithmetic says for the caller's float32
ray and corners, where the float edge test may put a ray that passes within a fraction of an
ulp of an edge on the wrong side of it. The reference is bench/oracle.py's exact_hit_t (the
ray and corners as Fractions, a point on an edge a hit)."""
import os
import sys

import numpy as np
import pytest

import sightline_kd as sk

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
from bench.oracle import exact_hit_t  # noqa: E402

ALGORITHMS = ("ta_b", "ta_b_single", "ta_a")

# From the bench's city-101k camera rays (ray 13747): it passes 0.2 of a float32 ulp outside the
# vertical edge of a box's face and meets the wall behind. The float test, sightline's and
# Embree's alike, hits the face.
FACE = [[22.75, 18.75, 1.5], [22.75, 18.75, 3.0], [23.25, 18.75, 1.5]]
WALL = [[23.5, 19.5, 0.0], [23.5, 19.5, 2.5], [22.5, 19.5, 2.5]]
EYE = [-14.625, -24.375, 38.125]
GRAZE = [0.566467821598053, 0.653616726398468, -0.5327215194702148]


def test_the_city_graze_misses_the_face_with_exact_edges():
    V = np.array(FACE + WALL, np.float32)
    T = np.array([[0, 1, 2], [3, 4, 5]], np.int32)
    O, D = np.array([EYE], np.float32), np.array([GRAZE], np.float32)
    assert exact_hit_t(V, T, O[0], D[0], 0) is None and exact_hit_t(V, T, O[0], D[0], 1) is not None
    assert sk.KDTree(V, T).intersect(O, D).prim[0] == 0  # the float test: the face
    tree = sk.KDTree(V, T, exact_edges=True)
    for algorithm in ALGORITHMS:
        assert tree.intersect(O, D, algorithm=algorithm).prim[0] == 1, algorithm


def bumpy_grid(n=12, seed=5):
    """A height field of n x n quads, two triangles each, corners as float32."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.linspace(-1, 1, n + 1), np.linspace(-1, 1, n + 1))
    z = 0.02 * rng.standard_normal(x.shape)
    V = np.stack([x, y, z], -1).reshape(-1, 3).astype(np.float32)
    T = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = i * (n + 1) + j, i * (n + 1) + j + 1, (i + 1) * (n + 1) + j + 1, (i + 1) * (n + 1) + j
            T += [[a, b, c], [a, c, d]]
    return V, np.array(T, np.int32)


def grid_edges(T):
    """Each edge of the mesh once, as (a, b), and how many triangles share it (1: a free edge)."""
    count = {}
    for t in T:
        for k in range(3):
            e = tuple(sorted((int(t[k]), int(t[(k + 1) % 3]))))
            count[e] = count.get(e, 0) + 1
    edges = np.array(sorted(count), np.int64)
    return edges, np.array([count[tuple(e)] for e in edges])


def rays_at_edges(V, edges, count, seed):
    """Rays from above the grid aimed at random points of the given edges, each pushed off its
    edge, across it, by up to two float32 ulps of the aim point's distance: about half pass on
    either side. Returns O, D and each ray's edge's two corner indices."""
    rng = np.random.default_rng(seed)
    pick = edges[rng.integers(0, len(edges), count)]
    a, b = pick[:, 0], pick[:, 1]
    A, B = V[a].astype(np.float64), V[b].astype(np.float64)
    P = A + rng.random(count)[:, None] * (B - A)
    O = P + np.array([0.0, 0.0, 3.0]) + 0.8 * (rng.random((count, 3)) - 0.5) * [1, 1, 0]
    along = (B - A) / np.linalg.norm(B - A, axis=1, keepdims=True)
    across = np.cross(along, P - O)
    across /= np.linalg.norm(across, axis=1, keepdims=True)
    P = P + across * (rng.random(count) - 0.5)[:, None] * 4 * 2.0 ** -24 * np.linalg.norm(P - O, axis=1)[:, None]
    O32 = O.astype(np.float32)
    return O32, (P - O32).astype(np.float32), a, b


def exact_answers(V, T, O, D, a, b):
    """Per ray, the triangles around its edge's two corners that exact arithmetic says it meets
    (a ray aimed there meets nothing else of the height field)."""
    around = {}
    for i, t in enumerate(T):
        for v in t:
            around.setdefault(int(v), set()).add(i)
    hits = []
    for i in range(len(O)):
        near = around[int(a[i])] | around[int(b[i])]
        hits.append({p for p in near if exact_hit_t(V, T, O[i], D[i], p) is not None})
    return hits


@pytest.fixture(scope="module")
def grid_rays():
    V, T = bumpy_grid()
    edges, shared = grid_edges(T)
    O, D, a, b = rays_at_edges(V, edges[shared == 2], 600, seed=7)
    return V, T, O, D, exact_answers(V, T, O, D, a, b)


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_rays_at_edges_answer_as_exact_arithmetic(grid_rays, algorithm):
    V, T, O, D, exact = grid_rays
    assert all(exact), "a ray aimed into the grid meets it (watertight, exactly)"
    tree = sk.KDTree(V, T, exact_edges=True)
    hits = tree.intersect(O, D, algorithm=algorithm)
    wrong = [i for i in range(len(O)) if int(hits.prim[i]) not in exact[i]]
    assert wrong == []
    assert tree.occluded(O, D, algorithm=algorithm).all()


def test_the_float_test_gets_some_of_them_wrong(grid_rays):
    """The rays above are hard ones: without exact_edges some hit a triangle they pass by (never
    a gap: the float test is watertight too)."""
    V, T, O, D, exact = grid_rays
    hits = sk.KDTree(V, T).intersect(O, D)
    assert (hits.prim >= 0).all()
    wrong = sum(int(hits.prim[i]) not in exact[i] for i in range(len(O)))
    assert wrong >= 5


def test_free_edges_answer_as_exact_arithmetic():
    """Rays grazing the grid's outer edges, where no neighbour takes a ray the edge lets pass:
    hit or miss is exact arithmetic's, one ray at a time and in packets, closest and any hit."""
    V, T = bumpy_grid(6, seed=8)
    edges, shared = grid_edges(T)
    assert (shared == 1).sum() == 4 * 6
    O, D, a, b = rays_at_edges(V, edges[shared == 1], 400, seed=9)
    exact = exact_answers(V, T, O, D, a, b)
    hit = np.array([bool(e) for e in exact])
    assert 100 < hit.sum() < 300
    tree = sk.KDTree(V, T, exact_edges=True)
    for algorithm in ALGORITHMS:
        np.testing.assert_array_equal(tree.occluded(O, D, algorithm=algorithm), hit)
        prim = tree.intersect(O, D, algorithm=algorithm).prim
        assert all((int(p) in e) if e else p == -1 for p, e in zip(prim, exact)), algorithm


def test_exact_edges_is_off_by_default_and_checked():
    assert sk.default_build_options()["exact_edges"] is False
    with pytest.raises(TypeError, match="exact_edges"):
        sk.KDTree(*bumpy_grid(2), exact_edges=1.5)


@pytest.mark.parametrize("algorithm", ("ta_b", "ta_b_single"))
def test_closed_meshes_leak_nothing_with_exact_edges(algorithm):
    """test_leaks' rays at the vertices and edge midpoints of closed meshes, on exact edges: every
    ray from inside hits, and an outside ray misses only where exact arithmetic finds no triangle
    in its way (its float32 direction passes a convex corner or a silhouette edge by a rounding)."""
    import nk_leaks
    passed_by = 0
    for name, V, T, inside in nk_leaks.closed_meshes():
        Vs, O, D, n_in = nk_leaks.leak_rays(V, T, inside, (0.0, 0.0, 0.0), on_planes=True)
        tree = sk.KDTree(Vs, T, exact_edges=True)
        hits = tree.intersect(O, D, algorithm=algorithm)
        assert hits.hit[:n_in].all(), name
        np.testing.assert_array_equal(tree.occluded(O, D, algorithm=algorithm), hits.hit)
        for i in np.nonzero(~hits.hit)[0]:
            assert all(exact_hit_t(Vs, T, O[i], D[i], p) is None for p in range(len(T))), (name, i)
            passed_by += 1
    assert passed_by >= 1  # the box city has one: its rays are hard enough to tell
