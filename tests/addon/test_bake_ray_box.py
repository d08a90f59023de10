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


def test_count_meeting_a_box_agrees_with_sampling_each_segment(offset):
    """SurfaceRays.count_meeting (the rays a bake's tree is built for) against a dense
    sampling of each segment in float64, with rays parallel to a slab inside and outside it."""
    rng = np.random.default_rng(5)
    n = 3000
    points = rng.uniform(-2, 2, size=(n, 3))
    normals = np.tile([0.0, 0.0, 1.0], (n, 1))
    goals = points + rng.normal(size=(n, 3))
    goals[:200, 2] = points[:200, 2]  # parallel to the z slabs (d.z is 0 after the offset too)
    rays = offset.prepare_from_surface(points, normals, goals, True, 1.0, "skip", 1.0)
    lo, hi = np.array([-0.5, -0.7, -0.3]), np.array([0.6, 0.4, 0.9])
    o, d = rays.o.astype(np.float64), rays.d.astype(np.float64)
    t0 = np.broadcast_to(np.asarray(rays.tmin, np.float64), (n,))
    t1 = np.broadcast_to(np.asarray(rays.tmax, np.float64), (n,))
    s = np.linspace(0.0, 1.0, 4001)
    inside = np.zeros(n, bool)
    for k in range(0, len(s), 500):
        t = t0[:, None] + (t1 - t0)[:, None] * s[None, k:k + 500]
        p = o[:, None, :] + t[:, :, None] * d[:, None, :]
        inside |= np.all((p >= lo) & (p <= hi), axis=2).any(axis=1)
    counted = rays.count_meeting(lo, hi)
    assert 0 < inside.sum() <= counted <= inside.sum() + 5  # sampling can miss a grazing corner
    assert rays.count_meeting(lo + 10, hi + 10) == 0


def test_count_meeting_of_many_rays_scales_an_even_sample(offset):
    """Above COUNT_SAMPLE rays count_meeting tests an even sample and scales its count (it only
    sizes a tree): within 2 % of every ray's count here, and every ray counted below it."""
    rng = np.random.default_rng(6)
    n = 4 * offset.COUNT_SAMPLE + 123
    points = rng.uniform(-2, 2, size=(n, 3))
    normals = np.tile([0.0, 0.0, 1.0], (n, 1))
    rays = offset.prepare_from_surface(points, normals, points + rng.normal(size=(n, 3)), True, 1.0, "normal", 2.0)
    lo, hi = np.array([-0.5, -0.7, -0.3]), np.array([0.6, 0.4, 0.9])
    every = rays.count_meeting(lo, hi, sample=None)
    assert 0.05 * n < every < 0.5 * n
    assert abs(rays.count_meeting(lo, hi) - every) <= 0.02 * every
    few = offset.SurfaceRays(rays.method, rays.o[:offset.COUNT_SAMPLE], rays.d[:offset.COUNT_SAMPLE], rays.tmin,
                             rays.tmax[:offset.COUNT_SAMPLE])
    assert few.count_meeting(lo, hi) == few.count_meeting(lo, hi, sample=None)
    assert rays.count_meeting(lo + 10, hi + 10) == 0


def test_a_light_plan_is_the_same_on_one_thread_and_on_several(ext, monkeypatch):
    """plan_light_rays makes its batches on PLAN_THREADS threads; the plan must not depend on it."""
    vis = importlib.import_module(MODULE + ".addon.core.visibility")
    lights_mod = importlib.import_module(MODULE + ".addon.core.lights")
    m = np.eye(4)
    m[:3, 3] = (0.5, 0.2, 4.0)
    lights = [lights_mod.LightParams(type="AREA", matrix_world=tuple(map(tuple, m)), size=1.0),
              lights_mod.LightParams(type="POINT", matrix_world=tuple(map(tuple, m)), radius=0.2)]
    rng = np.random.default_rng(9)
    points = rng.uniform([-3, -3, -3], [3, 3, 6], size=(20000, 3))  # some behind the area light
    normals = np.tile([0.0, 0.0, 1.0], (20000, 1))
    monkeypatch.setattr(vis, "MAX_RAYS_PER_BATCH", 1 << 16)  # several batches per light
    plans = []
    for threads in (1, 3):
        monkeypatch.setattr(vis, "PLAN_THREADS", threads)
        plans.append(vis.plan_light_rays(points, normals, lights, 16, seed=2, magnitude=3.0))
    one, several = plans
    assert len(one.batches) == len(several.batches) > 4 and one.skipped == several.skipped > 0
    for a, b in zip(one.batches, several.batches):
        assert a[0] == b[0] and a[1] == b[1]
        for x, y in zip(a[2:4] + (a[4].o, a[4].d, a[4].tmax), b[2:4] + (b[4].o, b[4].d, b[4].tmax)):
            np.testing.assert_array_equal(x, y)
