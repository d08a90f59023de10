# SPDX-License-Identifier: GPL-3.0-or-later
"""A batch of rays in random order (shadow rays from scattered receivers) is traced in an order
of its own (native/src/ray_order.cpp): rays sorted by direction class and origin, so that
neighbours share packets and cached nodes. Every ray must still get its own answer, bit for
bit what it gets in any other batch. These sets are built so the reordering is what runs
(checked with numpy against the documented rule); small batches (under 256 rays) keep their
order, so tracing in chunks of 200 is the reference."""
import numpy as np
import pytest

import nk_city
import nk_oracle
import sightline_kd as sk

F32 = np.float32
CHUNK = 200  # below the batch size that is reordered


def could_share_packet(Oa, Da, Ob, Db, spread):
    """ray_order.cpp's pair rule: no zero direction component, one sign per axis, one dominant
    axis, slopes d[k] / d[kz] within 0.25 and origins within `spread` on every axis."""
    ka, kb = np.abs(Da).argmax(1), np.abs(Db).argmax(1)
    ok = (ka == kb) & (Da != 0).all(1) & (Db != 0).all(1) & ((Da > 0) == (Db > 0)).all(1)
    ok &= (np.abs(Oa - Ob) <= spread).all(1)
    rows = np.arange(len(Da))
    with np.errstate(invalid="ignore", divide="ignore"):  # zero and not-a-number rays fail anyway
        slope_a = Da / Da[rows, ka][:, None]
        slope_b = Db / Db[rows, kb][:, None]
    return ok & (np.abs(slope_a - slope_b) <= 0.25).all(1)


def morton_order(O, D, lo, hi):
    """The sort of ray_order.cpp in numpy: direction signs and dominant axis, then the origin's
    Morton code on a 256^3 grid."""
    with np.errstate(invalid="ignore"):  # not-a-number origins: cell 0, as in ray_order.cpp
        x = np.nan_to_num((O - lo) * (256 / (hi - lo)), nan=0.0, posinf=255.0, neginf=0.0)
    cell = np.clip(x, 0, 255).astype(np.int64)
    code = np.zeros(len(O), np.int64)
    for bit in range(8):
        for k in range(3):
            code |= ((cell[:, k] >> bit) & 1) << (3 * bit + k)
    signs = (D[:, 0] > 0) | (D[:, 1] > 0) << 1 | (D[:, 2] > 0) << 2
    key = signs.astype(np.int64) << 27 | np.abs(D).argmax(1).astype(np.int64) << 24 | code
    return np.argsort(key, kind="stable")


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


def chunked(fn, O, D, **kw):
    parts = [fn(O[i:i + CHUNK], D[i:i + CHUNK], **kw) for i in range(0, len(O), CHUNK)]
    if isinstance(parts[0], np.ndarray):
        return np.concatenate(parts)
    return {name: np.concatenate([getattr(p, name) for p in parts]) for name in ("t", "prim", "u", "v")}


def assert_reordered(tree, O, D):
    """The batch meets the rule for reordering: incoherent as given, coherent once sorted."""
    st = tree.stats
    lo, hi = np.array(st["bounds_min"], F32), np.array(st["bounds_max"], F32)
    spread = F32(max(hi - lo)) / F32(8)
    given = could_share_packet(O[:-1], D[:-1], O[1:], D[1:], spread).mean()
    s = morton_order(O, D, lo, hi)
    ordered = could_share_packet(O[s][:-1], D[s][:-1], O[s][1:], D[s][1:], spread).mean()
    assert given < 0.3 and ordered > 0.7, f"pairs that could share a packet: {given:.0%} given, {ordered:.0%} sorted"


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
