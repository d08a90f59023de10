# SPDX-License-Identifier: GPL-3.0-or-later
"""The tree keeps each triangle's corners as a first vertex and two 16-bit steps, with the
vertices in the order the triangles first use them (kdtree.h). A triangle whose corners lie
farther apart than that gets vertices of its own: it must answer exactly as a soup that gives
every triangle its own three vertices."""
import os

import numpy as np
import pytest

import nk_scenes
import sightline_kd as sk

FIELDS = ("t", "prim", "u", "v")


def in_callers_order(V, T, **options):
    """A tree kept in the caller's triangle order, whatever that order (geometry.cpp)."""
    before = os.environ.get("SIGHTLINE_KEEP_TRIANGLE_ORDER")
    os.environ["SIGHTLINE_KEEP_TRIANGLE_ORDER"] = "1"
    try:
        return sk.KDTree(V, T, **options)
    finally:
        if before is None:
            del os.environ["SIGHTLINE_KEEP_TRIANGLE_ORDER"]
        else:
            os.environ["SIGHTLINE_KEEP_TRIANGLE_ORDER"] = before


def soup_of(V, T):
    """The same triangles in the same order, each with three vertices of its own."""
    return V[T].reshape(-1, 3), np.arange(3 * len(T), dtype=np.int32).reshape(-1, 3)


def same_closest_hits(a_tree, b_tree, O, D, algorithm="ta_b"):
    """Asserts that both trees give the same closest hits, bit for bit; returns a_tree's."""
    a, b = a_tree.intersect(O, D, algorithm=algorithm), b_tree.intersect(O, D, algorithm=algorithm)
    for f in FIELDS:
        assert np.array_equal(getattr(a, f).view(np.int32), getattr(b, f).view(np.int32)), f
    return a


def assert_same_answers(a_tree, b_tree, O, D, rng, algorithm, min_hits):
    """Closest hits bit for bit, and any-hit answers for random segment lengths."""
    assert same_closest_hits(a_tree, b_tree, O, D, algorithm).hit.sum() > min_hits
    tmax = rng.random(len(O)).astype(np.float32) * 2
    assert np.array_equal(a_tree.occluded(O, D, tmax=tmax, algorithm=algorithm),
                          b_tree.occluded(O, D, tmax=tmax, algorithm=algorithm))


def first_use_steps(T):
    """Each triangle's largest step from its first corner, with vertices numbered by first use."""
    order = {}
    for v in T.ravel():
        order.setdefault(int(v), len(order))
    renumbered = np.vectorize(order.__getitem__)(T)
    return np.abs(renumbered[:, 1:] - renumbered[:, :1]).max(1)


@pytest.fixture(scope="module")
def long_torus():
    # 3000 x 12 vertices: the seam's triangles join the last ring to the first, 35,988 vertices back.
    V, T = nk_scenes.torus(3000, 12, R=1.0, r=0.05)
    steps = first_use_steps(T)
    seam = np.flatnonzero(steps > 32767)
    assert len(seam) == 24 and (steps <= 32767).sum() == len(T) - 24  # the case under test does occur
    return V, T, seam


def rays_at(V, T, tris, rng):
    """Rays from above each listed triangle to a random point inside it, and random rays."""
    w = rng.dirichlet((1, 1, 1), len(tris)).astype(np.float32)
    targets = np.einsum("nk,nkc->nc", w, V[T[tris]])
    O = targets + np.float32([0.0, 0.0, 1.0])
    O2, D2 = nk_scenes.random_rays(20_000, V.min(0), V.max(0), seed=5)
    return np.vstack([O, O2]).astype(np.float32), np.vstack([targets - O, D2]).astype(np.float32)


def test_far_corners_answer_as_a_soup(long_torus, algorithm):
    V, T, seam = long_torus
    mesh, soup = sk.KDTree(V, T), sk.KDTree(*soup_of(V, T))
    rng = np.random.default_rng(8)
    aimed = np.repeat(seam, 40)
    O, D = rays_at(V, T, aimed, rng)
    a = same_closest_hits(mesh, soup, O, D, algorithm)
    # The aimed rays reach the seam from above: most hit a seam triangle first (the torus' top).
    assert np.isin(a.prim[: len(aimed)], seam).mean() > 0.4
    assert a.hit[len(aimed):].sum() > 500
    tmax = rng.random(len(O)).astype(np.float32) * 2
    assert np.array_equal(mesh.occluded(O, D, tmax=tmax, algorithm=algorithm),
                          soup.occluded(O, D, tmax=tmax, algorithm=algorithm))
    # The same tree over the same coordinates, with 4 bytes per triangle less for a mesh's corners.
    ms, ss = mesh.stats, soup.stats
    for key in ("nodes", "leaves", "triangle_refs", "max_depth"):
        assert ms[key] == ss[key], key
    assert ms["bytes"] < ss["bytes"]


def test_vertex_order_and_unused_vertices_do_not_change_answers(scene_by_name, algorithm):
    # Vertices shuffled and padded with unused ones: renumbered by first use, the same tree.
    s = scene_by_name("torus")
    rng = np.random.default_rng(11)
    extra = rng.random((500, 3)).astype(np.float32) * 50
    perm = rng.permutation(len(s.V) + len(extra))
    V_all = np.vstack([s.V, extra])
    inverse = np.empty_like(perm)
    inverse[perm] = np.arange(len(perm))
    shuffled = sk.KDTree(V_all[perm], inverse[s.T].astype(np.int32))
    O, D = nk_scenes.random_rays(20_000, s.V.min(0), s.V.max(0), seed=12)
    assert same_closest_hits(s.tree, shuffled, O, D, algorithm).hit.sum() > 1000
    assert s.tree.stats["bytes"] == shuffled.stats["bytes"]


@pytest.fixture(scope="module")
def shuffled_torus():
    # 400 x 200 vertices, its 160,000 triangles in a random order: numbered by first use in that
    # order, about half the triangles' corners would lie more than a 16-bit step apart.
    V, T = nk_scenes.torus(400, 200, R=1.0, r=0.3)
    perm = np.random.default_rng(21).permutation(len(T))
    shuffled = np.ascontiguousarray(T[perm])
    assert (first_use_steps(shuffled) > 32767).mean() > 0.3  # the case under test does occur
    assert (first_use_steps(T) > 32767).mean() < 0.01  # in its own order only the seam's 400
    # The soup is kept in the caller's order: a soup in a scattered order is reordered too.
    return (V, T), (V, shuffled), sk.KDTree(V, shuffled), in_callers_order(*soup_of(V, shuffled))


def test_shuffled_triangles_keep_short_steps(shuffled_torus):
    # The tree keeps the triangles in a spatial order instead, and numbers the vertices by first
    # use in it (geometry.cpp): the shuffled mesh takes the bytes of the mesh in its own order
    # and 4 per triangle for the caller's ids, not the far path's 36 more for half of them.
    (V, T), _, mesh, _ = shuffled_torus
    ordered = sk.KDTree(V, T)
    per_tri = lambda tree: tree.stats["bytes"] / len(T)
    assert per_tri(mesh) <= per_tri(ordered) + 4 + 0.5
    for key in ("nodes", "leaves", "triangle_refs", "max_depth"):
        assert mesh.stats[key] == ordered.stats[key], key


def test_shuffled_triangles_answer_as_a_soup(shuffled_torus, algorithm):
    # The same triangles in the same order, each with vertices of its own: every answer the same
    # bit for bit, so each triangle kept its own corners through the renumbering.
    _, (V, T), mesh, soup = shuffled_torus
    rng = np.random.default_rng(22)
    O, D = rays_at(V, T, rng.integers(0, len(T), 5000), rng)
    assert_same_answers(mesh, soup, O, D, rng, algorithm, min_hits=5000)


@pytest.mark.parametrize("huge", [False, True])
def test_shuffled_triangles_with_unusual_coordinates_answer_as_a_soup(shuffled_torus, huge):
    # The spatial numbering gives every coordinate a cell: NaN and infinities among the vertices
    # (their triangles are degenerate) leave the box to the finite ones, and a few vertices near
    # float's limit (huge) fall outside the box of the middle 98 %, so the other vertices still
    # get cells of their own and the steps stay short. The answers are the soup's.
    _, (V, T), _, _ = shuffled_torus
    rng = np.random.default_rng(24)
    O, D = rays_at(V, T, rng.integers(0, len(T), 3000), rng)  # aimed at the torus as it was
    V = V.copy()
    odd = np.random.default_rng(23).choice(len(V), 40, replace=False)
    V[odd[:10], 0] = np.nan
    V[odd[10:20], 1] = np.inf
    V[odd[20:30], 2] = -np.inf
    if huge:
        V[odd[30:], :] = np.float32(3e38)
    mesh = sk.KDTree(V, T)
    soup = in_callers_order(*soup_of(V, T))
    assert mesh.stats["degenerate_triangles"] == soup.stats["degenerate_triangles"] > 0
    assert mesh.stats["bytes"] < soup.stats["bytes"] - 20 * len(T)  # the mesh's steps stayed short
    assert same_closest_hits(mesh, soup, O, D).hit.sum() > 5000


def test_ties_go_to_the_callers_lower_id_in_the_trees_own_order(shuffled_torus, algorithm):
    # Where the tree keeps the triangles in an order of its own (the shuffled torus), a hit names
    # the caller's id, and of triangles hit at the same t the caller's lowest id wins. Rays aimed
    # at vertices meet several triangles at one float t. In one leaf (a step costs more than
    # testing every triangle) no leaf boundary decides a tie, so the answer must be the soup's,
    # kept in the caller's order.
    _, (V, T), _, _ = shuffled_torus
    one_leaf = dict(traversal_cost=1e6)
    mesh = sk.KDTree(V, T, **one_leaf)
    soup = in_callers_order(*soup_of(V, T), **one_leaf)
    assert mesh.stats["leaves"] == soup.stats["leaves"] == 1
    assert mesh.stats["bytes"] < soup.stats["bytes"] - 20 * len(T)  # the tree's own order was taken
    vertices = np.random.default_rng(25).choice(len(V), 300, replace=False)
    O = (V[vertices] + np.float32([0.0, 0.0, 1.0])).astype(np.float32)
    D = np.tile(np.float32([0.0, 0.0, -1.0]), (len(O), 1))
    assert same_closest_hits(mesh, soup, O, D, algorithm).hit.all()


def test_a_soup_in_a_scattered_order_is_kept_in_a_spatial_order(shuffled_torus, algorithm):
    # A soup keeps its corners one step apart in any order, so only the order's locality shows
    # that it is scattered (geometry.cpp, order_scatters): the shuffled soup is kept in a spatial
    # order (4 bytes per triangle for the caller's ids) and answers as in the caller's order;
    # the same soup in the torus's own order is kept as it is.
    (V, T), (_, shuffled), _, in_order = shuffled_torus
    soup = sk.KDTree(*soup_of(V, shuffled))
    assert soup.stats["bytes"] == in_order.stats["bytes"] + 4 * len(T)
    ordered_soup = soup_of(V, T)
    assert sk.KDTree(*ordered_soup).stats["bytes"] == in_callers_order(*ordered_soup).stats["bytes"]
    rng = np.random.default_rng(26)
    O, D = rays_at(V, shuffled, rng.integers(0, len(T), 3000), rng)
    assert_same_answers(soup, in_order, O, D, rng, algorithm, min_hits=3000)
