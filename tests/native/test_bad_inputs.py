# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad input raises ValueError or TypeError naming the problem; every numeric dtype and any
strides are accepted and answer exactly as contiguous float32 does."""
import ctypes

import numpy as np
import pytest

import nk_scenes
import sightline_kd as sk


@pytest.fixture(scope="module")
def small():
    V, T = nk_scenes.uv_sphere(8, 16)
    O, D = nk_scenes.random_rays(500, V.min(0), V.max(0), seed=51)
    return V, T, sk.KDTree(V, T), O, D


@pytest.mark.parametrize("V, T, error, words", [
    (np.zeros((4, 2)), np.zeros((1, 3), int), ValueError, "vertices"),
    (np.zeros(12), np.zeros((1, 3), int), ValueError, "vertices"),
    (np.zeros((4, 3)), np.zeros((1, 4), int), ValueError, "triangles"),
    (np.zeros((4, 3)), np.zeros(3, int), ValueError, "triangles"),
    (np.zeros((4, 3)), np.array([[0, 1, -1]]), ValueError, "negative"),
    (np.zeros((4, 3)), np.array([[0, 1, 4]]), ValueError, "4"),
    (np.zeros((4, 3)), np.array([[0, 1, 2]], np.float32), TypeError, "integer"),
    (np.zeros((4, 3)), np.array([[0.0, 1.0, 2.0]]), TypeError, "integer"),
    (np.array([["a", "b", "c"]]), np.zeros((0, 3), int), TypeError, "vertices"),
    (np.zeros((4, 3), complex), np.zeros((0, 3), int), TypeError, "vertices"),
    (np.zeros((4, 3)), np.array([[0, 1, 2**40]]), ValueError, "vertex index"),
])
def test_bad_geometry(V, T, error, words):
    with pytest.raises(error, match=words):
        sk.KDTree(V, T)


@pytest.mark.parametrize("options, error, words", [
    ({"traversal_cos": 1.0}, TypeError, "unknown build option 'traversal_cos'"),
    ({"traversal_cost": -1.0}, ValueError, "traversal_cost"),
    ({"traversal_cost": 0.0}, ValueError, "traversal_cost"),
    ({"intersection_cost": -2.0}, ValueError, "intersection_cost"),
    ({"intersection_cost": float("nan")}, ValueError, "intersection_cost"),
    ({"traversal_cost": float("inf")}, ValueError, "traversal_cost"),
    ({"empty_bonus": 1.0}, ValueError, "empty_bonus"),
    ({"empty_bonus": 1.5}, ValueError, "empty_bonus"),
    ({"empty_bonus": -0.1}, ValueError, "empty_bonus"),
    ({"max_leaf_size": -1}, ValueError, "max_leaf_size"),
    ({"max_leaf_size": 2.5}, TypeError, "max_leaf_size"),
    ({"max_depth": -3}, ValueError, "max_depth"),
    ({"max_depth": 1000}, ValueError, "max_depth"),
    ({"threads": -1}, ValueError, "threads"),
    ({"threads": "2"}, TypeError, "threads"),
    ({"perfect_splits": "yes"}, TypeError, "perfect_splits"),
    ({"precise_t": "no"}, TypeError, "precise_t"),
    ({"leaf_cost": -1.0}, ValueError, "leaf_cost"),
    ({"leaf_cost": float("nan")}, ValueError, "leaf_cost"),
    ({"leaf_cost": float("inf")}, ValueError, "leaf_cost"),
    ({"leaf_cost": "1"}, TypeError, "leaf_cost"),
    ({"duplicate_cost": -0.5}, ValueError, "duplicate_cost"),
    ({"duplicate_cost": float("nan")}, ValueError, "duplicate_cost"),
    ({"duplicate_cost": float("inf")}, ValueError, "duplicate_cost"),
    ({"duplicate_cost": None}, TypeError, "duplicate_cost"),
    ({"precise_t": 0.5}, TypeError, "precise_t"),
    ({"exact_edges": "yes"}, TypeError, "exact_edges"),
    ({"traversal_cost": "1"}, TypeError, "traversal_cost"),
])
def test_bad_build_options(small, options, error, words):
    V, T = small[0], small[1]
    with pytest.raises(error, match=words):
        sk.KDTree(V, T, **options)


def test_build_option_extremes_that_are_allowed(small):
    V, T = small[0], small[1]
    for options in ({"empty_bonus": 0.0}, {"max_depth": 1}, {"max_leaf_size": 0}, {"threads": None},
                    {"perfect_splits": False}, {"max_depth": 100}, {"leaf_cost": 0.0},
                    {"duplicate_cost": 0.0}, {"duplicate_cost": 1e30}):
        assert sk.KDTree(V, T, **options).stats["triangles"] == len(T)


@pytest.mark.parametrize("flag, default", [("precise_t", 1), ("exact_edges", 0)])
def test_library_refuses_an_option_the_wrapper_cannot_send(small, flag, default):
    """precise_t and exact_edges are 0 or 1 in the C ABI; the wrapper only sends a bool, so 2 is
    tried directly."""
    from sightline_kd import _abi
    lib = _abi.lib()
    V = np.ascontiguousarray(small[0], np.float32)
    T = np.ascontiguousarray(small[1], np.int32)
    options = _abi.BuildOptionsC()
    lib.sl_build_options_default(ctypes.byref(options))
    assert getattr(options, flag) == default
    setattr(options, flag, 2)
    handle = ctypes.c_void_p()
    status = lib.sl_tree_build(V.ctypes.data_as(ctypes.POINTER(ctypes.c_float)), len(V),
                               T.ctypes.data_as(ctypes.POINTER(ctypes.c_int32)), len(T), ctypes.byref(options),
                               None, ctypes.byref(handle))
    assert status == _abi.SL_ERROR_INVALID_ARGUMENT and not handle.value
    assert f"{flag} must be 0 or 1".encode() in lib.sl_last_error()


def query_cases(n):
    z3, z = np.zeros((n, 3), np.float32), np.zeros(n, np.float32)
    return [
        (dict(origins=np.zeros((n, 2))), ValueError, "origins"),
        (dict(directions=np.zeros((n, 4))), ValueError, "directions"),
        (dict(origins=np.zeros(3 * n)), ValueError, "origins"),
        (dict(origins=z3[:-1]), ValueError, f"origins has {n - 1} rays but directions has {n}"),
        (dict(directions=np.zeros((n + 1, 3))), ValueError, "directions has"),
        (dict(tmin=z[:-1]), ValueError, "tmin"),
        (dict(tmax=np.zeros((n, 1))), ValueError, "tmax"),
        (dict(tmin=np.zeros((n, 2))), ValueError, "tmin"),
        (dict(tmax="far"), TypeError, "tmax"),
        (dict(tmin=None), TypeError, "tmin"),
        (dict(origins=np.full((n, 3), "x")), TypeError, "origins"),
        (dict(algorithm="ta_c"), ValueError, "algorithm"),
        (dict(algorithm=None), ValueError, "algorithm"),
        (dict(algorithm=0), ValueError, "algorithm"),
        (dict(threads=0), ValueError, "threads"),
        (dict(threads=-2), ValueError, "threads"),
        (dict(threads=1.5), TypeError, "threads"),
        (dict(threads=True), TypeError, "threads"),
    ]


@pytest.mark.parametrize("method", ["intersect", "occluded"])
@pytest.mark.parametrize("case", range(len(query_cases(4))))
def test_bad_queries(small, method, case):
    _, _, tree, O, D = small
    O, D = O[:4], D[:4]
    changes, error, words = query_cases(4)[case]
    args = dict(origins=O, directions=D)
    args.update(changes)
    with pytest.raises(error, match=words):
        getattr(tree, method)(**args)
    assert getattr(tree, method)(O, D) is not None  # the tree still works


def test_closed_tree_raises(small):
    V, T = small[0], small[1]
    tree = sk.KDTree(V, T)
    tree.close()
    with pytest.raises(ValueError, match="closed"):
        tree.intersect(np.zeros((1, 3)), np.ones((1, 3)))
    tree.close()  # twice is harmless


DTYPES = [np.float32, np.float64, np.float16, np.int32, np.int64, np.int16, np.uint8]


@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: np.dtype(d).name)
def test_any_numeric_dtype_gives_the_float32_answer(dtype):
    # Integer-valued geometry and rays, so every dtype represents them exactly.
    V = np.array([[0, 0, 0], [8, 0, 0], [0, 8, 0], [0, 0, 8]], dtype)
    T = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
    rng = np.random.default_rng(52)
    O = rng.integers(-2, 10, (300, 3)).astype(dtype)
    D = rng.integers(-3, 4, (300, 3)).astype(dtype)
    ref_tree = sk.KDTree(V.astype(np.float32), T.astype(np.int32))
    ref = ref_tree.intersect(O.astype(np.float32), D.astype(np.float32), tmax=np.float32(5))
    for tdtype in (np.int32, np.int64, np.uint16, np.int8):
        tree = sk.KDTree(V, T.astype(tdtype))
        got = tree.intersect(O, D, tmax=np.array(5, dtype))
        for name in ("t", "prim", "u", "v"):
            assert np.array_equal(getattr(got, name), getattr(ref, name), equal_nan=True), name
    assert ref.hit.sum() > 10


def test_non_contiguous_inputs_give_the_contiguous_answer(small):
    V, T, tree, O, D = small
    n = len(O)
    rng = np.random.default_rng(53)
    tmin = (rng.random(n) * 0.1).astype(np.float32)
    tmax = (1 + rng.random(n)).astype(np.float32)
    ref = tree.intersect(O, D, tmin=tmin, tmax=tmax)
    ref_occ = tree.occluded(O, D, tmin=tmin, tmax=tmax)
    # Strided views: every other row of a bigger array, Fortran order, column slices, reversed.
    Vb = np.zeros((2 * len(V), 5), np.float64)
    Vb[::2, 1:4] = V
    Tf = np.asfortranarray(T.astype(np.int64))
    Ob = np.zeros((n, 3), np.float64, order="F")
    Ob[:] = O
    Db = np.zeros((2 * n, 4), np.float32)
    Db[::2, :3] = D
    lo = np.zeros(2 * n, np.float64)
    lo[::2] = tmin
    hi = tmax[::-1].copy()[::-1]
    strided = sk.KDTree(Vb[::2, 1:4], Tf)
    got = strided.intersect(Ob, Db[::2, :3], tmin=lo[::2], tmax=hi)
    for name in ("t", "prim", "u", "v"):
        assert np.array_equal(getattr(got, name), getattr(ref, name)), name
    assert np.array_equal(strided.occluded(Ob, Db[::2, :3], tmin=lo[::2], tmax=hi), ref_occ)
    assert ref.hit.sum() > 50


def test_lists_are_accepted():
    tree = sk.KDTree([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    hits = tree.intersect([[0.2, 0.2, 1]], [[0, 0, -1]])
    assert hits.prim.tolist() == [0] and hits.t.tolist() == [1.0]
