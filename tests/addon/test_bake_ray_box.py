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


def _segment_points(rays):
    """The exact (float64) starts, ends and middles of the SurfaceRays' segments that are not
    empty (an "epsilon" start can lie past a short segment's end)."""
    o, d = rays.o.astype(np.float64), rays.d.astype(np.float64)
    t1 = np.broadcast_to(np.asarray(rays.tmax, np.float64), (len(o),))
    t0 = np.broadcast_to(np.asarray(rays.tmin, np.float64), (len(o),))
    ok = t0 <= t1
    return [o[ok] + t[:, None] * d[ok] for t in (t0[ok], t1[ok], 0.5 * (t0[ok] + t1[ok]))]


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
    points_on = _segment_points(rays)
    assert len(points_on[0]) > 0  # (at 1e-5 the fixed epsilon empties nearly all: that method's known flaw)
    for p in points_on:
        assert np.all(p >= lo) and np.all(p <= hi)
    o, d = rays.o.astype(np.float64), rays.d.astype(np.float64)
    t1 = np.asarray(rays.tmax, np.float64)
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


def _plan_rays(plan):
    """Every batch's SurfaceRays, in the plan's order."""
    return [batch[4] for batch in plan.batches()]


def test_a_light_plan_is_the_same_on_one_thread_and_on_several(core, monkeypatch):
    """LightPlan.batches makes its batches on PLAN_THREADS threads; the rays must not depend on it."""
    vis = core.visibility
    points, normals = _receivers(20000)
    monkeypatch.setattr(vis, "MAX_RAYS_PER_BATCH", 1 << 16)  # several batches per light
    made = []
    for threads in (1, 3):
        monkeypatch.setattr(vis, "PLAN_THREADS", threads)
        made.append(list(vis.plan_light_rays(points, normals, _two_lights(core), 16, seed=2, magnitude=3.0).batches()))
    one, several = made
    assert len(one) == len(several) > 4 and sum(b[5] for b in one) == sum(b[5] for b in several) > 0
    for (job_a, traced_a, wa, la, ra, _), (job_b, traced_b, wb, lb, rb, _) in zip(one, several):
        assert (job_a[0], job_a[2], traced_a) == (job_b[0], job_b[2], traced_b)
        for x, y in ((wa, wb), (la, lb), (ra.o, rb.o), (ra.d, rb.d), (ra.tmax, rb.tmax)):
            np.testing.assert_array_equal(x, y)


def test_a_light_trace_makes_its_rays_a_few_batches_ahead_and_bakes_the_same(core, monkeypatch):
    """trace_light_plan makes each batch's rays as it goes (LightPlan.batches): when it traces
    a batch, at most PLAN_THREADS + 1 more have been begun, so a bake holds a few batches' rays
    whatever its size; and the values do not depend on the batches' size (each receiver has
    its own samples however the receivers are sliced)."""
    vis = core.visibility
    sk = importlib.import_module(MODULE + ".sightline_kd")
    points, normals = _receivers(12000)
    # An occluder over part of the receivers: a square at z = 2.
    tree = sk.KDTree(np.array([[-1, -1, 2], [1, -1, 2], [1, 1, 2], [-1, 1, 2]], np.float32),
                     np.array([[0, 1, 2], [0, 2, 3]], np.int32))
    make, trace = vis.light_batch, vis.occluded_prepared
    made, ahead = [], []
    monkeypatch.setattr(vis, "light_batch", lambda *args, **kw: made.append(1) or make(*args, **kw))
    monkeypatch.setattr(vis, "occluded_prepared", lambda *args, **kw: ahead.append(len(made)) or trace(*args, **kw))
    lit = {}
    for size in (1 << 30, 1 << 14):
        monkeypatch.setattr(vis, "MAX_RAYS_PER_BATCH", size)
        made.clear()
        ahead.clear()
        plan = vis.plan_light_rays(points, normals, _two_lights(core), 16, seed=1, magnitude=6.0)
        lit[size] = vis.trace_light_plan(tree, plan)
        assert len(ahead) == len(made) == len(plan.jobs)
    assert len(plan.jobs) > 8  # the small batches': the bound below then bites
    assert all(count <= traced + 1 + vis.PLAN_THREADS + 1 for traced, count in enumerate(ahead))
    np.testing.assert_array_equal(lit[1 << 14], lit[1 << 30])
    lit = lit[1 << 14]
    assert lit.min() == 0 and lit.max() == 1 and np.any((lit > 0) & (lit < 1))  # shadows, light, penumbrae


def test_a_light_plans_ray_count_from_a_sample_of_its_receivers(core):
    """LightPlan.rays_meeting, which sizes a bake's tree, counts the rays from an even sample of
    the receivers: within 3 % of the count over every ray."""
    vis = core.visibility
    points, normals = _receivers(40000)
    plan = vis.plan_light_rays(points, normals, _two_lights(core), 16, seed=1, magnitude=6.0)
    lo, hi = np.array([-1.0, -1, 1.9]), np.array([1.0, 1, 2.1])
    every = sum(rays.count_meeting(lo, hi) for rays in _plan_rays(plan))
    assert sum(len(r) for r in _plan_rays(plan)) > 10 * vis.COUNT_RAYS  # so the count is a sample's
    assert 0.05 * 40000 * 16 < every and abs(plan.rays_meeting(lo, hi) - every) <= 0.03 * every
    assert plan.rays_meeting(lo + 100, hi + 100) == 0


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
    made = _plan_rays(plan)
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


def _every_light_kind(core, scale, rng):
    """One light of each kind and shape, turned and stretched, at 2 to 5 from the origin."""
    L = core.lights.LightParams
    lights = []
    for kind, extra in (("POINT", dict(radius=0.0)), ("POINT", dict(radius=0.4)), ("SPOT", dict(radius=0.3)),
                        ("AREA", dict(shape="SQUARE", size=1.5)), ("AREA", dict(shape="RECTANGLE", size=2.0, size_y=0.3)),
                        ("AREA", dict(shape="DISK", size=0.7)), ("AREA", dict(shape="ELLIPSE", size=0.4, size_y=1.9))):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        m = np.eye(4)
        m[:3, :3] = q * rng.uniform(0.5, 2.0, 3)  # turned, and scaled unevenly
        place = rng.normal(size=3)
        m[:3, 3] = place / np.linalg.norm(place) * rng.uniform(2.0, 5.0) * scale  # among or beyond the receivers
        if "radius" in extra:
            extra = dict(extra, radius=extra["radius"] * scale)
        if "size" in extra:
            extra = {k: (v * scale if k.startswith("size") else v) for k, v in extra.items()}
        lights.append(L(type=kind, matrix_world=tuple(map(tuple, m)), **extra))
    return lights


@pytest.mark.parametrize("method", ["normal", "epsilon", "skip"])
@pytest.mark.parametrize("scale", [1e-5, 1.0, 1e5])
def test_the_light_reach_box_holds_every_traced_segment(core, method, scale):
    """light_reach_box, made from the lights' shapes and the receivers before any ray, holds
    every segment a plan of the same receivers traces (the export and the tree leave out what
    it does not hold): each kind of light alone, among or beyond the receivers, so that its
    shape sets some of the box's sides; normals of every direction, so that many receivers see
    the light behind their surface (the offset's other side), and of length 0; points at 0
    (the offset's absolute step); three scales."""
    vis = core.visibility
    rng = np.random.default_rng(11)
    n = 3000
    points = rng.uniform(-3, 3, size=(n, 3)) * scale
    points[:50] = 0.0
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals[50:60] = 0.0
    for light in _every_light_kind(core, scale, rng):
        lo, hi = vis.light_reach_box(points, normals, [light], method=method, magnitude=3.0 * scale)
        plan = vis.plan_light_rays(points, normals, [light], 16, seed=5, method=method, magnitude=3.0 * scale)
        for rays in _plan_rays(plan):
            for p in _segment_points(rays):
                assert np.all(p >= lo) and np.all(p <= hi), light
        # and it is no larger than the receivers and the light's shape need (a spot's cone and
        # an area light's back leave rays out of the plan, not out of the box)
        centre = np.asarray(light.matrix_world)[:3, 3]
        reach = 2.0 * max(light.radius, light.size, light.size_y)  # the matrix stretches by at most 2
        assert np.all(lo >= np.minimum(points.min(0), centre - reach) - 1e-3 * scale), light
        assert np.all(hi <= np.maximum(points.max(0), centre + reach) + 1e-3 * scale), light


def test_the_light_reach_box_is_tight_over_a_lit_floor(core):
    """Receivers on a floor with lights above: the box's floor side is the traced rays' own, so
    the floor's plane, just below every offset origin, lies outside it (the export leaves the
    floor out). Its top may reach as far as the point light's radius above the highest target,
    which lies on a disk facing the receivers."""
    vis = core.visibility
    rng = np.random.default_rng(4)
    points = np.column_stack([rng.uniform(-5, 5, (20000, 2)), np.zeros(20000)])
    normals = np.tile([0.0, 0.0, 1.0], (20000, 1))
    lights = _two_lights(core)
    lo, hi = vis.light_reach_box(points, normals, lights, magnitude=5.0)
    plan = vis.plan_light_rays(points, normals, lights, 4, seed=5, magnitude=5.0)
    exact_lo, exact_hi = vis._box_of(_plan_rays(plan))
    assert lo[2] > 0.0
    np.testing.assert_allclose(lo, exact_lo, rtol=0, atol=1e-5)
    assert np.all(hi >= exact_hi) and np.all(hi <= exact_hi + 0.2 + 1e-5)


def test_the_light_reach_box_is_none_where_rays_are_unbounded(core):
    """A sun's rays have no end, and a receiver that is not finite has rays of no known place:
    no box, so nothing is left out."""
    vis = core.visibility
    points, normals = _receivers(100)
    sun = core.lights.LightParams(type="SUN", matrix_world=tuple(map(tuple, np.eye(4))), angle=0.1)
    assert vis.light_reach_box(points, normals, [_two_lights(core)[0], sun]) is None
    points[7, 1] = np.nan
    assert vis.light_reach_box(points, normals, _two_lights(core)) is None
    normals[3, 0] = np.inf
    assert vis.light_reach_box(points[:5], normals[:5], _two_lights(core), method="normal") is None
    assert vis.light_reach_box(points[:0], normals[:0], _two_lights(core)) is None


def test_each_receiver_gets_the_sides_its_rays_leave_from(core, offset):
    """origin_boxes for one receiver at a time holds the origin of each of its rays: the side
    of the surface a ray leaves from is decided per ray, so a receiver whose tangent plane
    passes through the light, or just misses it, gets both sides or the right one."""
    vis = core.visibility
    rng = np.random.default_rng(8)
    m = np.eye(4)
    m[:3, 3] = (0.3, -0.2, 2.0)
    light = core.lights.LightParams(type="POINT", matrix_world=tuple(map(tuple, m)), radius=0.5)
    points = rng.uniform(-2, 2, size=(300, 3))
    to_light = m[:3, 3] - points
    # Normals whose plane passes within -1.5 to 1.5 radii of the light's centre.
    side = np.cross(to_light, rng.normal(size=(300, 3)))
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    lean = rng.uniform(-1.5, 1.5, 300) * 0.5 / np.linalg.norm(to_light, axis=1)
    normals = side + lean[:, None] * to_light / np.linalg.norm(to_light, axis=1, keepdims=True)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    plan = vis.plan_light_rays(points, normals, [light], 64, seed=2, magnitude=2.0)
    ((_, _, _, live, rays, _),) = plan.batches()
    owner = np.repeat(np.arange(300), 64)[live]
    goal = core.lights.target_box(light)
    both = 0
    for i in range(300):
        (lo, hi), = offset.origin_boxes(points[i:i + 1], normals[i:i + 1], [goal], "normal", 2.0)
        o = rays.o[owner == i].astype(np.float64)
        assert np.all(o >= lo) and np.all(o <= hi), i
        both += len(np.unique(o, axis=0)) == 2
    assert 50 < both < 250  # many receivers' rays leave from both sides, many from one


def test_a_sphere_lights_box_reaches_its_radius(core):
    """Receivers on a ring round a point light, in its horizontal plane: each sees the light as
    a disk standing upright, so the targets reach almost the radius above and below the
    centre, and the box holds them with no more than that."""
    vis = core.visibility
    angle = np.linspace(0.0, 2.0 * np.pi, 4000, endpoint=False)
    points = np.column_stack([4.0 * np.cos(angle), 4.0 * np.sin(angle), np.full(4000, 1.0)])
    normals = np.column_stack([-np.cos(angle), -np.sin(angle), np.zeros(4000)])  # facing the light
    m = np.eye(4)
    m[:3, 3] = (0.0, 0.0, 1.0)
    light = core.lights.LightParams(type="POINT", matrix_world=tuple(map(tuple, m)), radius=0.5)
    lo, hi = vis.light_reach_box(points, normals, [light], magnitude=4.0)
    plan = vis.plan_light_rays(points, normals, [light], 16, seed=1, magnitude=4.0)
    exact_lo, exact_hi = vis._box_of(_plan_rays(plan))
    assert lo[2] <= exact_lo[2] < 0.52 and 1.48 < exact_hi[2] <= hi[2]
    assert lo[2] > 0.5 - 1e-5 and hi[2] < 1.5 + 1e-5


def test_a_light_traces_seconds_count_the_making_of_its_rays(core, monkeypatch):
    """The rays per second a light bake reports are its trace's, rays made included: the native
    calls overlap the making of the rays, and their time alone would be a speed no bake has."""
    import time
    vis = core.visibility
    sk = importlib.import_module(MODULE + ".sightline_kd")
    tree = sk.KDTree(np.array([[-1, -1, 2], [1, -1, 2], [1, 1, 2]], np.float32), np.array([[0, 1, 2]], np.int32))
    make = vis.LightPlan.make
    monkeypatch.setattr(vis.LightPlan, "make", lambda self, job: time.sleep(0.1) or make(self, job))
    monkeypatch.setattr(vis, "PLAN_THREADS", 1)
    monkeypatch.setattr(vis, "MAX_RAYS_PER_BATCH", 1 << 12)
    points, normals = _receivers(1024)  # 4 batches a light at 16 samples
    tracker = vis.Tracker()
    vis.trace_light_plan(tree, vis.plan_light_rays(points, normals, _two_lights(core), 16), tracker=tracker)
    assert tracker.rays > 0 and tracker.seconds >= 8 * 0.1


@pytest.mark.parametrize("kind", ["SPOT", "AREA"])
def test_may_light_is_false_only_where_every_ray_has_weight_0(core, kind):
    """lights.may_light, which keeps a dark receiver's rays out of the box: every receiver
    with a ray of weight above 0 may be lit, at a spot's cone edge (where the light's radius
    bends a ray into the cone) as behind an area light's plane, sheared or not; and most dark
    ones are not."""
    rng = np.random.default_rng(12)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    m = np.eye(4)
    # An area light's matrix sheared too (a parent's uneven scale turned), so its square's
    # corners lie at different depths along its axis.
    m[:3, :3] = q if kind == "SPOT" else q + 0.6 * rng.normal(size=(3, 3))
    m[:3, 3] = (0.4, -0.3, 0.2)
    extra = dict(radius=0.6, spot_size=0.8) if kind == "SPOT" else dict(shape="RECTANGLE", size=1.5, size_y=0.5)
    light = core.lights.LightParams(type=kind, matrix_world=tuple(map(tuple, m)), **extra)
    points = rng.uniform(-4, 4, size=(20000, 3))
    _, _, w = core.lights.light_rays(light, points, 64, seed=3)
    lit = w.max(axis=1) > 0
    may = core.lights.may_light(light, points)
    assert lit.sum() > 1000 and not np.any(lit & ~may)
    assert (~may).sum() > 0.5 * (~lit).sum()


def test_a_narrow_spots_box_holds_its_cone_not_the_floor(core):
    """A spot over a wide floor lights a disk of it: the box holds that disk's rays and the
    light, not the floor's dark rest (whose rays have weight 0 and are never traced)."""
    vis = core.visibility
    side = np.linspace(-10.0, 10.0, 201)
    x, y = np.meshgrid(side, side)
    points = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    m = np.eye(4)
    m[:3, 3] = (1.0, 2.0, 5.0)  # pointing down its -Z
    spot = core.lights.LightParams(type="SPOT", matrix_world=tuple(map(tuple, m)), radius=0.2, spot_size=0.4)
    lo, hi = vis.light_reach_box(points, normals, [spot], magnitude=10.0)
    plan = vis.plan_light_rays(points, normals, [spot], 16, seed=1, magnitude=10.0)
    exact_lo, exact_hi = vis._box_of(_plan_rays(plan))
    assert np.all(lo <= exact_lo) and np.all(hi >= exact_hi)
    footprint = 5.0 * np.tan(0.2) + 0.2 + 0.2  # the cone's radius on the floor, the light's, a grid step
    assert np.all(lo[:2] > np.array([1.0, 2.0]) - footprint - 0.2) and np.all(hi[:2] < np.array([1.0, 2.0]) + footprint + 0.2)


def test_an_area_lights_box_leaves_out_what_lies_behind_it(core):
    """An area light under a ceiling, facing the floor: the ceiling's receivers lie behind its
    emitting face, so their rays (all of weight 0) add nothing to the box."""
    vis = core.visibility
    rng = np.random.default_rng(2)
    floor = np.column_stack([rng.uniform(-3, 3, (4000, 2)), np.zeros(4000)])
    ceiling = np.column_stack([rng.uniform(-3, 3, (4000, 2)), np.full(4000, 5.0)])
    points = np.concatenate([floor, ceiling])
    normals = np.concatenate([np.tile([0.0, 0.0, 1.0], (4000, 1)), np.tile([0.0, 0.0, -1.0], (4000, 1))])
    m = np.eye(4)
    m[:3, 3] = (0.0, 0.0, 3.0)
    area = core.lights.LightParams(type="AREA", matrix_world=tuple(map(tuple, m)), size=1.0)
    lo, hi = vis.light_reach_box(points, normals, [area], magnitude=5.0)
    assert 3.0 <= hi[2] < 3.0 + 1e-4 and lo[2] > 0.0
