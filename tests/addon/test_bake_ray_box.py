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
    """A bake counts the rays that meet the scene's box on sample(), an even sample of at most
    COUNT_SAMPLE rays that stands for all (it only sizes a tree): within 2 % of every ray's
    count here, and every ray where there are no more."""
    rng = np.random.default_rng(6)
    n = 4 * offset.COUNT_SAMPLE + 123
    points = rng.uniform(-2, 2, size=(n, 3))
    normals = np.tile([0.0, 0.0, 1.0], (n, 1))
    rays = offset.prepare_from_surface(points, normals, points + rng.normal(size=(n, 3)), True, 1.0, "normal", 2.0)
    lo, hi = np.array([-0.5, -0.7, -0.3]), np.array([0.6, 0.4, 0.9])
    every = rays.count_meeting(lo, hi)
    assert 0.05 * n < every < 0.5 * n
    sample = rays.sample()
    assert len(sample) <= offset.COUNT_SAMPLE and sample.stands_for == n
    assert abs(sample.count_meeting(lo, hi) - every) <= 0.02 * every
    few = offset.SurfaceRays(rays.method, rays.o[:offset.COUNT_SAMPLE], rays.d[:offset.COUNT_SAMPLE], rays.tmin,
                             rays.tmax[:offset.COUNT_SAMPLE])
    assert few.sample() is few
    assert sample.count_meeting(lo + 10, hi + 10) == 0


def _two_lights(core):
    m = np.eye(4)
    m[:3, 3] = (0.5, 0.2, 4.0)
    return [core.lights.LightParams(type="AREA", matrix_world=tuple(map(tuple, m)), size=1.0),
            core.lights.LightParams(type="POINT", matrix_world=tuple(map(tuple, m)), radius=0.2)]


def _receivers(count):
    rng = np.random.default_rng(9)
    points = rng.uniform([-3, -3, -3], [3, 3, 6], size=(count, 3))  # some behind the area light
    return points, np.tile([0.0, 0.0, 1.0], (count, 1))


def test_a_light_plan_is_the_same_on_one_thread_and_on_several(core, monkeypatch):
    """plan_light_rays makes its batches on PLAN_THREADS threads; the plan must not depend on it."""
    vis = core.visibility
    points, normals = _receivers(20000)
    monkeypatch.setattr(vis, "MAX_RAYS_PER_BATCH", 1 << 16)  # several batches per light
    plans = []
    for threads in (1, 3):
        monkeypatch.setattr(vis, "PLAN_THREADS", threads)
        plans.append(vis.plan_light_rays(points, normals, _two_lights(core), 16, seed=2, magnitude=3.0))
    one, several = plans
    assert len(one.batches) == len(several.batches) > 4 and one.skipped == several.skipped > 0
    for a, b in zip(one.batches, several.batches):
        assert (a.sl, a.traced) == (b.sl, b.traced)
        (wa, la, ra), (wb, lb, rb) = one.rays(a), several.rays(b)
        for x, y in ((wa, wb), (la, lb), (ra.o, rb.o), (ra.d, rb.d), (ra.tmax, rb.tmax)):
            np.testing.assert_array_equal(x, y)


def test_a_light_plan_over_its_memory_budget_makes_its_rays_again_and_bakes_the_same(core, monkeypatch):
    """A plan keeps the rays of its first batches up to KEEP_RAYS and makes the others again
    when it traces them: the same box, ray count and visibility as a plan that keeps them all."""
    vis = core.visibility
    sk = importlib.import_module(MODULE + ".sightline_kd")
    points, normals = _receivers(12000)
    # An occluder over part of the receivers: a square at z = 2.
    tree = sk.KDTree(np.array([[-1, -1, 2], [1, -1, 2], [1, 1, 2], [-1, 1, 2]], np.float32),
                     np.array([[0, 1, 2], [0, 2, 3]], np.int32))
    monkeypatch.setattr(vis, "MAX_RAYS_PER_BATCH", 1 << 14)
    lo, hi = np.array([-1.0, -1, 1.9]), np.array([1.0, 1, 2.1])
    results = []
    for budget in (1 << 30, 3 << 14):
        monkeypatch.setattr(vis, "KEEP_RAYS", budget)
        plan = vis.plan_light_rays(points, normals, _two_lights(core), 16, seed=1, magnitude=6.0)
        held = sum(len(b.kept[2]) for b in plan.batches if b.kept is not None)
        results.append((plan, held, vis.trace_light_plan(tree, plan)))
    (every, held_all, lit_all), (bounded, held, lit) = results
    assert len(bounded.batches) > 8 and held <= 3 << 14 < held_all
    assert sum(b.kept is None for b in bounded.batches) > 4
    np.testing.assert_array_equal(bounded.box()[0], every.box()[0])
    np.testing.assert_array_equal(bounded.box()[1], every.box()[1])
    assert bounded.rays_meeting(lo, hi) == every.rays_meeting(lo, hi) > 0
    np.testing.assert_array_equal(lit, lit_all)
    assert lit.min() == 0 and lit.max() == 1 and np.any((lit > 0) & (lit < 1))  # shadows, light, penumbrae


def test_the_compare_mode_traces_the_light_bakes_own_rays(core):
    """sightline.compare_with_embree's shadow rays (shadow_batch) are the rays a light bake of the
    same receivers traces, so its agreement figures speak for the bake."""
    import types
    compare_op = importlib.import_module(MODULE + ".addon.operators.compare")
    rng = np.random.default_rng(3)
    vertices = rng.uniform(-2, 2, size=(600, 3)).astype(np.float32)
    triangles = rng.integers(0, 600, size=(400, 3)).astype(np.int32)
    geometry = types.SimpleNamespace(vertices=vertices, triangles=triangles)
    lights = _two_lights(core)
    o, d, tmax = compare_op.shadow_batch(geometry, lights, 4, seed=5)
    normals = core.compare.vertex_normals(vertices, triangles)
    used = np.linalg.norm(normals, axis=1) > 0
    plan = core.visibility.plan_light_rays(vertices[used].astype(np.float64), normals[used], lights, 4, seed=5,
                                           magnitude=core.offset.magnitude_of(vertices))
    made = [plan.rays(b)[2] for b in plan.batches]
    assert len(o) == sum(len(r) for r in made) > 0
    np.testing.assert_array_equal(o, np.concatenate([r.o for r in made]))
    np.testing.assert_array_equal(d, np.concatenate([r.d for r in made]))
    np.testing.assert_array_equal(tmax, np.concatenate([r.tmax for r in made]))


def test_the_compare_mode_holds_at_most_max_shadow_rays(core, monkeypatch):
    """At many samples the compare mode takes fewer receivers (every k-th), not more memory."""
    import types
    compare_op = importlib.import_module(MODULE + ".addon.operators.compare")
    rng = np.random.default_rng(4)
    vertices = rng.uniform(-2, 2, size=(3000, 3)).astype(np.float32)
    geometry = types.SimpleNamespace(vertices=vertices, triangles=rng.integers(0, 3000, size=(3000, 3)).astype(np.int32))
    monkeypatch.setattr(compare_op, "MAX_SHADOW_RAYS", 4096)
    o, d, tmax = compare_op.shadow_batch(geometry, _two_lights(core), 64, seed=1)
    assert 1024 <= len(o) <= 4096 and len(d) == len(tmax) == len(o)
    o1, _, _ = compare_op.shadow_batch(geometry, _two_lights(core), 4096, seed=1)  # one receiver at least
    assert 0 < len(o1) <= 2 * 4096
