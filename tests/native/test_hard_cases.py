# SPDX-License-Identifier: GPL-3.0-or-later
"""The hard cases of DESIGN.md not covered by test_split_planes / test_leaks, each with both
traversals: +-0 direction components, grazing rays, coplanar overlapping triangles,
degenerate triangles, extreme scales and offsets, planar scenes, many identical triangles,
empty scenes and rays that can hit nothing."""
import numpy as np
import pytest

import nk_oracle
import nk_scenes
import sightline_kd as sk

F32 = np.float32
INF = np.inf
NAN = np.nan

FAR_ROUNDING = ("TA_A far from the origin: plane distances t = (s - o) / d round by more than the "
                "scene's detail and children the ray crosses are skipped (measured: 158 of 3000 rays "
                "at offset 1e3 / scale 1e-3, 25 at offset 1e5)")



@pytest.mark.parametrize("scene", ["sphere", "soup"])
def test_signed_zero_direction_components(scene, algorithm):
    V, T = nk_scenes.uv_sphere(8, 16) if scene == "sphere" else nk_scenes.random_soup(200, seed=4, size=0.15)
    tree = sk.KDTree(V, T)
    O, D = nk_scenes.random_rays(3000, V.min(0), V.max(0), seed=31)
    rng = np.random.default_rng(32)
    pick = rng.integers(0, 6, len(D))
    answers = []
    for zero in (F32(0.0), F32(-0.0)):
        Dz = D.copy()
        for k in range(3):
            Dz[pick == k, k] = zero
            Dz[pick == k + 3, (k + 1) % 3] = zero
            Dz[pick == k + 3, (k + 2) % 3] = zero
        hits = tree.intersect(O, Dz, algorithm=algorithm)
        nk_oracle.check_against_oracle(V, T, O, Dz, hits)
        answers.append(hits)
    assert np.array_equal(answers[0].prim, answers[1].prim)
    assert np.allclose(answers[0].t, answers[1].t, rtol=1e-6)


ROOF_PLANE = ("TA_A (pbrt tie rule, unrepaired): the ray from (-1, 1.1931620, 2), in the roof plane "
              "z = 2 and heading down by 1e-9, gets t = -0 < t_entry and is sent above the plane "
              "only, where the triangles touching z = 2 from below are not referenced (the mark "
              "goes if the build references touching triangles on both sides)")


@pytest.mark.parametrize("algorithm", [
    "ta_b", pytest.param("ta_a", marks=pytest.mark.xfail(strict=True, reason=ROOF_PLANE))])
def test_grazing_rays_over_roofs_are_exact(algorithm):
    """Horizontal rays across a row of buildings at a roof height h, one float below and one
    above: at h and below they hit (roof edge or wall), above they pass. Exact box oracle."""
    boxes = np.array([((0, 0, 0), (1, 1, 2)), ((2, 0, 0), (3, 1, 3)), ((4, 0, 0), (5, 1, 2))], F32)
    V, T = nk_scenes.boxes_mesh(boxes)
    tree = sk.KDTree(V, T)
    rng = np.random.default_rng(33)
    O, D = [], []
    for h in (2.0, 3.0):
        for z in (np.nextafter(F32(h), F32(-1)), F32(h), np.nextafter(F32(h), F32(9))):
            y = rng.uniform(-0.5, 1.5, 200).astype(F32)
            O.append(np.column_stack([np.full(200, -1, F32), y, np.full(200, z, F32)]))
            dz = rng.choice([F32(0.0), F32(-0.0), F32(1e-9), F32(-1e-9)], 200)
            D.append(np.column_stack([np.ones(200, F32), rng.uniform(-0.05, 0.05, 200).astype(F32), dz]))
    O, D = np.concatenate(O).astype(F32), np.concatenate(D).astype(F32)
    truth, _ = nk_oracle.segment_meets_boxes(O, D, 0.0, INF, boxes)
    hits = tree.intersect(O, D, algorithm=algorithm)
    assert 0.2 < truth.mean() < 0.9
    assert np.array_equal(hits.hit, truth), f"{int((hits.hit != truth).sum())} wrong"
    assert np.array_equal(tree.occluded(O, D, algorithm=algorithm), truth)


def test_grazing_rays_along_sphere_silhouette(algorithm):
    """Rays tangent to a tessellated sphere within 1e-3 of its radius: oracle agreement."""
    V, T = nk_scenes.uv_sphere(16, 32)
    tree = sk.KDTree(V, T)
    rng = np.random.default_rng(34)
    n = 2000
    a = rng.normal(size=(n, 3)); a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(a, rng.normal(size=(n, 3))); b /= np.linalg.norm(b, axis=1, keepdims=True)
    r = 1 + rng.uniform(-1e-3, 1e-3, (n, 1)) - 0.01  # the facets lie within 1 - cos(pi/16) of 1
    O = (a * r - 3 * b).astype(F32)
    D = b.astype(F32)
    hits = tree.intersect(O, D, algorithm=algorithm)
    nk_oracle.check_against_oracle(V, T, O, D, hits)


def test_coplanar_overlapping_triangles_tie_to_lower_id(algorithm):
    """Three triangles in z = 0.5 overlapping in a common region, hit straight down. The hit
    is a triangle containing the point, at t = 2.5 up to rounding; the one chosen is the
    smallest float32 t each triangle gives alone, ties (equal t) to the lower id. (The
    watertight test's t differs by an ulp between coplanar triangles, so an exact tie is not
    guaranteed.)"""
    V = np.array([[0, 0, .5], [4, 0, .5], [0, 4, .5],
                  [1, 1, .5], [5, 1, .5], [1, 5, .5],
                  [4, 4, .5], [0, 4, .5], [4, 0, .5]], F32)
    T = np.array([[6, 7, 8], [0, 1, 2], [3, 4, 5]], np.int32)  # the ids do not follow the order
    tree = sk.KDTree(V, T)
    rng = np.random.default_rng(35)
    xy = rng.uniform(-0.5, 5.5, (5000, 2))
    O = np.column_stack([xy, np.full(len(xy), 3.0)]).astype(F32)
    D = np.tile(np.array([[0, 0, -1]], F32), (len(O), 1))
    hits = tree.intersect(O, D, algorithm=algorithm)
    alone = np.stack([sk.KDTree(V, T[i:i + 1]).intersect(O, D).t for i in range(3)], axis=1)
    expect = np.where(np.isfinite(alone).any(axis=1), np.argmin(alone, axis=1), -1)  # argmin: lowest id on ties
    assert np.array_equal(hits.prim, expect)
    assert np.array_equal(hits.t, alone.min(axis=1))
    assert np.all(np.abs(hits.t[hits.hit] - 2.5) <= 4e-7)
    unsure = np.zeros(len(O), bool)
    inside = np.zeros((len(O), 3), bool)
    for tri in range(3):
        t64, _, amb = nk_oracle.brute_force(V, T[tri:tri + 1], O, D)
        inside[:, tri], unsure = np.isfinite(t64), unsure | amb
    ok = ~unsure & hits.hit
    assert np.all(inside[ok, hits.prim[ok]])
    assert np.array_equal(hits.hit[~unsure], inside[~unsure].any(axis=1))
    assert (inside.sum(axis=1) >= 2).sum() > 500
    assert np.array_equal(tree.occluded(O, D, algorithm=algorithm), hits.hit)


def test_degenerate_triangles_are_never_hit_and_counted(algorithm):
    V, T = nk_scenes.random_soup(300, seed=6, size=0.15)
    good = len(T)
    bad_v = np.array([[0.2, 0.2, 0.2], [0.4, 0.4, 0.4], [0.6, 0.6, 0.6],   # collinear
                      [0.5, 0.5, 0.5],                                    # repeated
                      [NAN, 0.5, 0.5], [0.5, INF, 0.5], [-INF, 0, 0], [0.3, 0.7, NAN]], F32)
    base = len(V)
    bad_t = np.array([[0, 1, 2], [3, 3, 3], [3, 3, 0], [0, 4, 1], [5, 1, 2], [6, 0, 1], [7, 7, 2],
                      [0, 1, 0]], np.int32) + base
    V2 = np.concatenate([V, bad_v])
    # interleave: degenerate triangles between the good ones
    T2 = np.insert(T, [0, 50, 100, 150, 200, 250, 300, 300], bad_t, axis=0)
    is_bad = np.zeros(len(T2), bool)
    is_bad[np.isin(T2, bad_t).all(axis=1) & (T2 >= base).all(axis=1)] = True
    assert is_bad.sum() == 8
    tree = sk.KDTree(V2, T2)
    assert tree.stats["degenerate_triangles"] == 8
    assert tree.stats["triangles"] == good + 8
    O, D = nk_scenes.random_rays(5000, V.min(0), V.max(0), seed=36)
    hits = tree.intersect(O, D, algorithm=algorithm)
    assert not is_bad[hits.prim[hits.hit]].any()
    clean = sk.KDTree(V, T).intersect(O, D, algorithm=algorithm)
    index_of_good = np.nonzero(~is_bad)[0]
    assert np.array_equal(hits.hit, clean.hit)
    assert np.array_equal(hits.prim[hits.hit], index_of_good[clean.prim[clean.hit]])
    assert np.array_equal(hits.t, clean.t)
    # Rays straight through the degenerate ones' (finite) points miss them too.
    O2 = np.array([[0.4, 0.4, -1], [0.5, 0.5, -1]], F32)
    D2 = np.array([[0, 0, 1], [0, 0, 1]], F32)
    onlybad = sk.KDTree(V2, T2[is_bad])
    assert not onlybad.intersect(O2, D2, algorithm=algorithm).hit.any()


def scale_cases():
    for scale, offset in [(1e-6, 0.0), (1e6, 0.0), (1.0, 1e5), (1e-3, 1e3), (1e6, 1e7)]:
        for alg in ("ta_b", "ta_a"):
            marks = []
            if alg == "ta_a" and offset / scale >= 1e5:
                marks = [pytest.mark.xfail(strict=True, reason=FAR_ROUNDING)]
            yield pytest.param(scale, offset, alg, marks=marks, id=f"{scale:g}-{offset:g}-{alg}")


@pytest.mark.parametrize("scale, offset, algorithm", list(scale_cases()))
def test_extreme_scales_and_offsets(scale, offset, algorithm):
    """The same sphere at 1e-6 and 1e6 scale and far from the origin: hits agree with the
    float64 oracle (t relative to the scene size)."""
    V, T = nk_scenes.uv_sphere(8, 16)
    Vs = (V.astype(np.float64) * scale + offset).astype(F32)
    tree = sk.KDTree(Vs, T)
    O, D = nk_scenes.random_rays(3000, Vs.min(0), Vs.max(0), seed=37)
    D = (D * scale).astype(F32)  # keep t of order 1
    hits = tree.intersect(O, D, algorithm=algorithm)
    assert hits.hit.sum() > 300
    nk_oracle.check_against_oracle(Vs, T, O, D, hits, t_rel=1e-4)


def test_all_triangles_in_one_plane(algorithm):
    rng = np.random.default_rng(38)
    n = 600
    c = rng.random((n, 1, 2))
    xy = (c + (rng.random((n, 3, 2)) - 0.5) * 0.05).reshape(-1, 2)
    V = np.column_stack([xy, np.full(len(xy), 0.25)]).astype(F32)
    T = np.arange(3 * n, dtype=np.int32).reshape(n, 3)
    tree = sk.KDTree(V, T)
    s = tree.stats
    assert s["bounds_min"][2] == s["bounds_max"][2] == F32(0.25)
    O, _ = nk_scenes.random_rays(2000, (0, 0, -1), (1, 1, 1), seed=39)
    aim = np.column_stack([rng.random((len(O), 2)), np.full(len(O), 0.25)])
    D = (aim - O).astype(F32)  # through random points of the plane
    hits = tree.intersect(O, D, algorithm=algorithm)
    assert hits.hit.sum() > 100
    t64, p64, amb = nk_oracle.brute_force(V, T, O, D)
    assert np.array_equal(hits.hit[~amb], np.isfinite(t64[~amb]))
    # Rays lying in the plane are coplanar with every triangle: they hit nothing.
    O2 = np.column_stack([rng.random((500, 2)) - 0.2, np.full(500, 0.25)]).astype(F32)
    D2 = np.column_stack([rng.normal(size=(500, 2)), np.zeros(500)]).astype(F32)
    assert not tree.intersect(O2, D2, algorithm=algorithm).hit.any()


def test_many_identical_triangles_build_terminates(algorithm):
    """10 000 copies of one triangle: the build stops (depth limit), the hit is triangle 0."""
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], F32)
    T = np.zeros((10000, 3), np.int32) + np.array([0, 1, 2], np.int32)
    tree = sk.KDTree(V, T)
    s = tree.stats
    assert s["triangles"] == 10000 and s["degenerate_triangles"] == 0
    assert s["max_depth"] <= 100
    O = np.array([[0.2, 0.2, 1], [0.7, 0.7, 1], [0.25, 0.25, -2]], F32)
    D = np.array([[0, 0, -1], [0, 0, -1], [0, 0, 1]], F32)
    hits = tree.intersect(O, D, algorithm=algorithm)
    assert hits.prim.tolist() == [0, -1, 0]
    assert hits.t[0] == 1 and hits.t[2] == 2
    assert tree.occluded(O, D, algorithm=algorithm).tolist() == [True, False, True]


def test_many_copies_of_a_mesh(algorithm):
    """A sphere repeated 50 times on the same vertices: answers equal the single sphere's with
    the lowest copy (ties by id)."""
    V, T = nk_scenes.uv_sphere(8, 16)
    tree = sk.KDTree(V, np.tile(T, (50, 1)))
    O, D = nk_scenes.random_rays(2000, V.min(0), V.max(0), seed=40)
    many = tree.intersect(O, D, algorithm=algorithm)
    one = sk.KDTree(V, T).intersect(O, D, algorithm=algorithm)
    assert np.array_equal(many.prim, one.prim)
    assert np.array_equal(many.t, one.t)


@pytest.mark.parametrize("kind", ["no_triangles", "no_vertices", "all_degenerate"])
def test_empty_scenes(kind, algorithm):
    if kind == "no_triangles":
        V, T = np.random.default_rng(0).random((5, 3)).astype(F32), np.zeros((0, 3), np.int32)
    elif kind == "no_vertices":
        V, T = np.zeros((0, 3), F32), np.zeros((0, 3), np.int32)
    else:
        V = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2], [NAN, 0, 0]], F32)
        T = np.array([[0, 1, 2], [0, 0, 1], [3, 1, 2]], np.int32)
    tree = sk.KDTree(V, T)
    s = tree.stats
    assert s["triangles"] == len(T)
    assert s["degenerate_triangles"] == (3 if kind == "all_degenerate" else 0)
    assert s["triangle_refs"] == 0
    O, D = nk_scenes.random_rays(100, (-1, -1, -1), (1, 1, 1), seed=41)
    hits = tree.intersect(O, D, algorithm=algorithm)
    assert np.all(hits.prim == -1) and np.all(np.isinf(hits.t))
    assert not tree.occluded(O, D, algorithm=algorithm).any()
    empty = tree.intersect(np.zeros((0, 3), F32), np.zeros((0, 3), F32), algorithm=algorithm)
    assert len(empty) == 0 and empty.t.dtype == np.float32 and empty.prim.dtype == np.int32


def test_rays_that_can_hit_nothing_miss(algorithm):
    """Zero, NaN and infinite directions, NaN or infinite origins, tmin > tmax and NaN bounds
    all miss, next to a normal ray that hits."""
    V = np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], F32)
    tree = sk.KDTree(V, np.array([[0, 1, 2]], np.int32))
    rows = [  # origin, direction, tmin, tmax, hits
        ((0, 0, 1), (0, 0, -1), 0.0, INF, True),
        ((0, 0, 1), (0, 0, 0), 0.0, INF, False),
        ((0, 0, 1), (-0.0, 0.0, -0.0), 0.0, INF, False),
        ((0, 0, 1), (NAN, 0, -1), 0.0, INF, False),
        ((0, 0, 1), (0, 0, NAN), 0.0, INF, False),
        ((0, 0, 1), (0, 0, -INF), 0.0, INF, False),
        ((NAN, 0, 1), (0, 0, -1), 0.0, INF, False),
        ((0, INF, 1), (0, 0, -1), 0.0, INF, False),
        ((0, 0, 1), (0, 0, -1), 2.0, 0.5, False),
        ((0, 0, 1), (0, 0, -1), 1.5, 1.0, False),
        ((0, 0, 1), (0, 0, -1), NAN, INF, False),
        ((0, 0, 1), (0, 0, -1), 0.0, NAN, False),
        ((0, 0, 1), (0, 0, -1), 1.0, 1.0, True),     # tmin == tmax == t: inclusive
        ((0, 0, 1), (0, 0, -1), 0.0, 0.99999994, False),
        ((0, 0, 1), (0, 0, -1), 1.0000001, INF, False),
        ((0, 0, 1), (0, 0, -2), 0.0, 0.5, True),      # t in units of the direction
        ((0, 0, 1), (0, 0, -1e-30), 0.0, INF, True),  # tiny but nonzero direction
    ]
    O = np.array([r[0] for r in rows], F32)
    D = np.array([r[1] for r in rows], F32)
    lo = np.array([r[2] for r in rows], F32)
    hi = np.array([r[3] for r in rows], F32)
    expect = np.array([r[4] for r in rows])
    hits = tree.intersect(O, D, tmin=lo, tmax=hi, algorithm=algorithm)
    assert hits.hit.tolist() == expect.tolist()
    assert np.all(np.isinf(hits.t[~expect])) and np.all(hits.prim[~expect] == -1)
    assert tree.occluded(O, D, tmin=lo, tmax=hi, algorithm=algorithm).tolist() == expect.tolist()
    assert hits.t[15] == 0.5
