# SPDX-License-Identifier: GPL-3.0-or-later
"""Progress counters and cancellation of batches and builds."""
import numpy as np
import pytest

import nk_scenes
import sightline_kd as sk


@pytest.fixture(scope="module")
def setup():
    V, T = nk_scenes.uv_sphere(16, 32)
    O, D = nk_scenes.random_rays(20_000, V.min(0), V.max(0), seed=71)
    return V, T, sk.KDTree(V, T), O, D


@pytest.mark.parametrize("method", ["intersect", "occluded"])
def test_progress_ends_with_every_ray_done(setup, method, algorithm):
    _, _, tree, O, D = setup
    p = sk.Progress()
    getattr(tree, method)(O, D, algorithm=algorithm, progress=p, threads=2)
    assert p.done == len(O) and p.fraction == 1.0 and not p.cancelled
    getattr(tree, method)(O[:10], D[:10], algorithm=algorithm, progress=p)  # reused: counts anew
    assert p.done == 10


@pytest.mark.parametrize("method", ["intersect", "occluded"])
def test_cancel_before_the_call_raises_and_the_tree_still_works(setup, method):
    _, _, tree, O, D = setup
    ref = tree.intersect(O, D)
    p = sk.Progress()
    p.cancel()
    assert p.cancelled
    with pytest.raises(sk.Cancelled):
        getattr(tree, method)(O, D, progress=p)
    assert p.done < len(O)
    again = tree.intersect(O, D, progress=sk.Progress())
    assert np.array_equal(again.t, ref.t) and np.array_equal(again.prim, ref.prim)
    assert np.array_equal(tree.occluded(O, D), ref.hit)


def test_build_progress_and_cancel(setup):
    V, T = setup[0], setup[1]
    p = sk.Progress()
    tree = sk.KDTree(V, T, progress=p)
    assert p.done == len(T) and tree.stats["triangles"] == len(T)
    c = sk.Progress()
    c.cancel()
    with pytest.raises(sk.Cancelled):
        sk.KDTree(V, T, progress=c)
    after = sk.KDTree(V, T, progress=p)  # building works again after a cancelled build
    assert after.stats["nodes"] == tree.stats["nodes"] and p.done == len(T)


def test_progress_on_empty_batch(setup):
    tree = setup[2]
    p = sk.Progress()
    tree.intersect(np.zeros((0, 3)), np.zeros((0, 3)), progress=p)
    assert p.done == 0 and p.fraction == 1.0
