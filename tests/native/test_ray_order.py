# SPDX-License-Identifier: GPL-3.0-or-later
"""A batch of rays in random order (shadow rays from scattered receivers) is traced in an order
of its own (native/src/ray_order.cpp): rays sorted by direction class and origin, so that
neighbours share packets and cached nodes. Every ray must still get its own answer, bit for
bit what it gets in any other batch. The tests check that the reordering is what runs
(KDTree.trace_order, sl_ray_order); small batches (under 256 rays) keep their order, so
tracing in chunks of 200 is the reference."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import nk_city
import nk_oracle
import sightline_kd as sk

F32 = np.float32
CHUNK = 200  # below the batch size that is reordered


def shadow_batch(n, seed):
    """Receivers on the city's ground (a split plane) and on its walls, shuffled, with shadow
    segments to one light."""
    boxes, V, T = nk_city.city()
    rng = np.random.default_rng(seed)
    ground = np.column_stack([rng.uniform(-0.9, 8.9, n), rng.uniform(-0.9, 8.9, n), np.zeros(n)])
    b = boxes[rng.integers(1, len(boxes), n)]
    wall = b[:, 0] + (b[:, 1] - b[:, 0]) * rng.random((n, 3))
    wall[:, 0] = b[:, 0, 0]  # on the box's low x face, exactly
    O = np.concatenate([ground, wall]).astype(F32)
    O = O[rng.permutation(len(O))]
    light = np.array([-6.3, 5.1, 12.0], F32)
    D = (light - O).astype(F32)
    return boxes, V, T, O, D


def camera(width, height):
    eye = np.array([-3.0, -2.5, 6.0], F32)
    gx, gy = np.meshgrid(np.linspace(-0.4, 0.4, width), np.linspace(-0.3, 0.3, height))
    D = np.stack([0.7 + gx, 0.6 + gy, np.full(gx.shape, -0.5)], -1).reshape(-1, 3).astype(F32)
    return np.ascontiguousarray(np.broadcast_to(eye, D.shape)), D


def test_small_random_and_unimagelike_batches_keep_their_order():
    """A batch under 256 rays is too small to gain, random rays would not become coherent, and
    a coherent batch that is no image in row order (one long sweep) has no tiles: all keep
    their order."""
    boxes, V, T, O, D = shadow_batch(1000, seed=14)
    tree = sk.KDTree(V, T)
    assert np.array_equal(tree.trace_order(O[:CHUNK], D[:CHUNK]), np.arange(CHUNK))
    rng = np.random.default_rng(5)
    rnd_o = rng.uniform(-1, 9, (3000, 3)).astype(F32)
    rnd_d = rng.standard_normal((3000, 3)).astype(F32)
    assert np.array_equal(tree.trace_order(rnd_o, rnd_d), np.arange(3000))
    sweep = np.linspace(0.0, 1.0, 3000, dtype=F32)
    sweep_d = np.stack([0.7 + 0.3 * sweep, 0.6 - 0.2 * sweep, np.full(3000, -0.5, F32)], -1).astype(F32)
    assert np.array_equal(tree.trace_order(np.broadcast_to(O[0], sweep_d.shape), sweep_d), np.arange(3000))
    with pytest.raises(ValueError, match="rays"):
        tree.trace_order(O[:10], D[:9])


@pytest.mark.parametrize("width, height", [(64, 48), (61, 45)])
def test_camera_rays_in_rows_are_traced_by_tiles_and_answer_by_rows(width, height):
    """An image in row order is traced in 8x8 tiles (each in Morton order, so a packet of eight
    is a 4x2 block of pixels), then its margins in row order; every pixel still gets its own
    answer, bit for bit as in small batches."""
    boxes, V, T = nk_city.city()
    tree = sk.KDTree(V, T)
    O, D = camera(width, height)
    order = assert_reordered(tree, O, D)
    py, px = np.divmod(order, width)
    tiles = (width // 8) * (height // 8) * 64
    assert tiles > 0
    for first in range(0, tiles, 8):
        xs, ys = px[first:first + 8], py[first:first + 8]
        assert xs.max() - xs.min() == 3 and ys.max() - ys.min() == 1, (first, xs, ys)
    for first in range(0, tiles, 64):
        assert px[first:first + 64].max() - px[first:first + 64].min() == 7
    hits = tree.intersect(O, D)
    ref = chunked(tree.intersect, O, D)
    for name in ("t", "prim", "u", "v"):
        assert getattr(hits, name).tobytes() == ref[name].tobytes(), f"{name} differs from the chunked batch"
    assert len(np.unique(hits.prim)) > 50  # buildings and ground, not one triangle
    occ = tree.occluded(O, D, tmax=8.0)
    assert 0.05 < occ.mean() < 0.95 and np.array_equal(occ, chunked(tree.occluded, O, D, tmax=8.0))


def chunked(fn, O, D, **kw):
    """fn over the batch in chunks small enough to keep their order; array bounds are cut alike."""
    def part(value, i):
        return value[i:i + CHUNK] if isinstance(value, np.ndarray) else value
    parts = [fn(O[i:i + CHUNK], D[i:i + CHUNK], **{k: part(v, i) for k, v in kw.items()})
             for i in range(0, len(O), CHUNK)]
    if isinstance(parts[0], np.ndarray):
        return np.concatenate(parts)
    return {name: np.concatenate([getattr(p, name) for p in parts]) for name in ("t", "prim", "u", "v")}


def assert_reordered(tree, O, D):
    """The library traces the batch in an order of its own (sl_ray_order)."""
    order = tree.trace_order(O, D)
    assert np.array_equal(np.sort(order), np.arange(len(O))), "not a permutation"
    assert not np.array_equal(order, np.arange(len(O))), "the batch kept its order"
    return order


@pytest.mark.parametrize("algorithm", ["ta_b", "ta_b_single", "ta_a"])
def test_reordered_shadow_rays_are_exact_and_their_own(algorithm):
    boxes, V, T, O, D = shadow_batch(3000, seed=11)
    tree = sk.KDTree(V, T)
    assert_reordered(tree, O, D)
    tmin = 1e-4
    occ = tree.occluded(O, D, tmin=tmin, tmax=1.0, algorithm=algorithm)
    assert np.array_equal(occ, chunked(tree.occluded, O, D, tmin=tmin, tmax=1.0, algorithm=algorithm))
    assert np.array_equal(occ, tree.occluded(O, D, tmin=tmin, tmax=1.0, algorithm=algorithm, threads=2))
    hits = tree.intersect(O, D, tmin=tmin, tmax=1.0, algorithm=algorithm)
    ref = chunked(tree.intersect, O, D, tmin=tmin, tmax=1.0, algorithm=algorithm)
    for name in ("t", "prim", "u", "v"):
        assert getattr(hits, name).tobytes() == ref[name].tobytes(), f"{name} differs from the chunked batch"
    assert np.array_equal(occ, hits.hit)
    if algorithm != "ta_a":  # TA_A misses hits from origins in split planes (test_hard_cases)
        truth, _ = nk_oracle.segment_meets_boxes(O, D, tmin, 1.0, boxes)
        assert 0.05 < truth.mean() < 0.95
        assert int((occ != truth).sum()) == 0


def test_per_ray_bounds_follow_their_rays_through_the_sort():
    """Each ray's own tmin and tmax: a sorted batch's chunks are copied in trace order before
    they are traced (native/src/batch.cpp, ChunkInputs), and every ray must still be traced
    with its own bounds, on one thread and on two, as in chunks that keep their order."""
    boxes, V, T, O, D = shadow_batch(3000, seed=13)
    tree = sk.KDTree(V, T)
    assert_reordered(tree, O, D)
    rng = np.random.default_rng(8)
    tmin = rng.uniform(0.0, 0.4, len(O)).astype(F32)
    tmax = rng.uniform(0.4, 1.0, len(O)).astype(F32)
    occ_ref = chunked(tree.occluded, O, D, tmin=tmin, tmax=tmax)
    hit_ref = chunked(tree.intersect, O, D, tmin=tmin, tmax=tmax)
    assert 0.05 < occ_ref.mean() < 0.95
    for threads in (1, 2):
        assert np.array_equal(tree.occluded(O, D, tmin=tmin, tmax=tmax, threads=threads), occ_ref)
        hits = tree.intersect(O, D, tmin=tmin, tmax=tmax, threads=threads)
        for name in ("t", "prim", "u", "v"):
            assert getattr(hits, name).tobytes() == hit_ref[name].tobytes(), f"{name} differs on {threads} threads"


def test_a_permuted_batch_gives_permuted_answers():
    """The same rays in another order, with per-ray bounds: each ray's answer follows it."""
    boxes, V, T, O, D = shadow_batch(2000, seed=12)
    tree = sk.KDTree(V, T)
    rng = np.random.default_rng(3)
    tmax = rng.uniform(0.2, 1.0, len(O)).astype(F32)
    p = rng.permutation(len(O))
    assert_reordered(tree, O[p], D[p])
    a = tree.intersect(O, D, tmin=1e-4, tmax=tmax)
    b = tree.intersect(O[p], D[p], tmin=1e-4, tmax=tmax[p])
    for name in ("t", "prim", "u", "v"):
        assert getattr(a, name)[p].tobytes() == getattr(b, name).tobytes(), f"{name} moved with the order"
    assert np.array_equal(tree.occluded(O, D, tmin=1e-4, tmax=tmax)[p], tree.occluded(O[p], D[p], tmin=1e-4, tmax=tmax[p]))


@pytest.mark.parametrize("kind", ["shadow", "camera"])
def test_the_order_is_the_same_for_any_thread_count(kind):
    """The threads that trace a batch make its order together first (a radix sort whose
    passes each thread does for its block of rays, or the tiles shared out): the order, and so
    every answer, is the one a single thread makes. 20,001 rays are 20 chunks of 1024, so 7
    threads make a team of 7 with blocks of unequal size."""
    if kind == "shadow":
        boxes, V, T, O, D = shadow_batch(10001, seed=15)
        O, D = O[:20001], D[:20001]
    else:
        boxes, V, T = nk_city.city()
        O, D = camera(157, 128)  # 20,096 rays: 19 by 16 tiles, a 5-column margin
    tree = sk.KDTree(V, T)
    one = assert_reordered(tree, O, D) if kind == "camera" else tree.trace_order(O, D, threads=1)
    assert not np.array_equal(one, np.arange(len(O))) and np.array_equal(np.sort(one), np.arange(len(O)))
    for threads in (1, 2, 3, 7):
        assert np.array_equal(tree.trace_order(O, D, threads=threads), one), f"{threads} threads"
    ref = tree.intersect(O, D, threads=1)
    for threads in (2, 3, 7):
        hits = tree.intersect(O, D, threads=threads)
        assert hits.t.tobytes() == ref.t.tobytes() and hits.prim.tobytes() == ref.prim.tobytes(), f"{threads} threads"
        assert np.array_equal(tree.occluded(O, D, tmax=0.5, threads=threads), tree.occluded(O, D, tmax=0.5, threads=1))
    with pytest.raises(ValueError, match="threads"):
        tree.trace_order(O, D, threads=-1)


def test_odd_rays_in_a_reordered_batch():
    """Rays the sort key clamps or cannot order (origins far outside the scene, not-a-number,
    zero and infinite directions) mixed into a reordered batch: no crash, and each ray gets the
    answer it gets alone."""
    boxes, V, T, O, D = shadow_batch(1500, seed=13)
    tree = sk.KDTree(V, T)
    odd_o = np.array([[1e30, 0, 0], [-1e30, 5, 5], [np.nan, 1, 1], [2, 2, 0.5], [2, 2, 0.5], [3, 3, 50]], F32)
    odd_d = np.array([[-1, 0, 0], [1, 0, 0], [0, 0, 1], [0, 0, 0], [np.inf, 1, 1], [0, 0, -1]], F32)
    O = np.concatenate([O, np.tile(odd_o, (20, 1))])
    D = np.concatenate([D, np.tile(odd_d, (20, 1))])
    p = np.random.default_rng(4).permutation(len(O))
    O, D = O[p], D[p]
    assert_reordered(tree, O, D)
    for algorithm in ("ta_b", "ta_a"):
        hits = tree.intersect(O, D, algorithm=algorithm)
        ref = chunked(tree.intersect, O, D, algorithm=algorithm)
        for name in ("t", "prim"):
            assert getattr(hits, name).tobytes() == ref[name].tobytes(), f"{name} differs ({algorithm})"
        assert np.array_equal(tree.occluded(O, D, algorithm=algorithm), chunked(tree.occluded, O, D, algorithm=algorithm))


EXACTNESS_MODULES = ("test_packets.py", "test_hard_cases.py", "test_leaks.py", "test_oracle.py", "test_regressions.py")


@pytest.mark.skipif(os.environ.get("SIGHTLINE_RAY_ORDER") == "sorted", reason="this is the sorted run itself")
def test_exactness_modules_with_every_batch_sorted():
    """The packet, hard-case, leak, oracle and regression tests again in a child process with
    SIGHTLINE_RAY_ORDER=sorted, so that every batch of 256 rays or more, coherent or not, is
    traced in sorted order: the split-plane origins and the rest must not care."""
    env = dict(os.environ, SIGHTLINE_RAY_ORDER="sorted")
    here = Path(__file__).parent
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-k", "not four_lanes",
                          *[str(here / m) for m in EXACTNESS_MODULES]],
                         cwd=here.parents[1], env=env, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
    assert " passed" in run.stdout and " failed" not in run.stdout
