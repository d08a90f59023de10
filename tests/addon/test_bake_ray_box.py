# SPDX-License-Identifier: GPL-3.0-or-later
"""The light bake's ray box (addon.core.offset.SurfaceRays.box) must hold every segment the
native query traces, computed the way the query computes it, for every offset method and at
every scale, and be None for a sun's unbounded rays."""
import importlib

import numpy as np
import pytest

from addon_env import MODULE


@pytest.fixture(scope="module")
def offset(ext):
    return importlib.import_module(MODULE + ".addon.core.offset")


@pytest.mark.parametrize("method", ["normal", "epsilon", "skip"])
@pytest.mark.parametrize("scale", [1e-5, 1.0, 1e5])
def test_the_box_holds_every_segment(offset, method, scale):
    rng = np.random.default_rng(3)
    n = 20000
    points = (rng.normal(size=(n, 3)) * scale + scale * 7).astype(np.float64)
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    goals = points + rng.normal(size=(n, 3)) * scale * 3
    tmax = rng.uniform(0.2, 1.0, n)
    rays = offset.prepare_from_surface(points, normals, goals, True, tmax, method, scale * 10)
    lo, hi = rays.box()
    o, d = rays.o.astype(np.float64), rays.d.astype(np.float64)
    t1 = np.asarray(rays.tmax, np.float64)
    t0 = np.broadcast_to(np.asarray(rays.tmin, np.float64), (n,))
    ok = t0 <= t1  # the others are empty (the "epsilon" start can lie past a short segment's end)
    assert ok.any()  # (at 1e-5 the fixed epsilon empties nearly all: that method's known flaw)
    for t in (t0[ok], t1[ok], 0.5 * (t0[ok] + t1[ok])):
        p = o[ok] + t[:, None] * d[ok]  # float64: the segment's exact points
        assert np.all(p >= lo) and np.all(p <= hi)
    # and the box is tight: within a millionth of the points' own extent
    ends = np.concatenate([o, o + t1[:, None] * d])
    assert np.all(np.abs(lo - ends.min(0)) <= 1e-6 * np.abs(ends).max(0))


def test_unbounded_rays_have_no_box(offset):
    p = np.zeros((4, 3))
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    rays = offset.prepare_from_surface(p, n, np.tile([0.0, 0.0, 1.0], (4, 1)), False, np.inf, "normal", 1.0)
    assert rays.box() is None
