# SPDX-License-Identifier: GPL-3.0-or-later
"""Per-vertex light and camera visibility over a built tree (pure numpy, no bpy)."""
import os
import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from contextlib import closing
from itertools import islice

import numpy as np

from . import camera as cam
from .lights import distinct_samples, light_rays, may_light, target_box
from .offset import occluded_prepared, origin_boxes, padded_box, prepare_from_surface, scene_magnitude

MAX_RAYS_PER_BATCH = 1 << 20  # bounds memory: ~200 MB of float64 temporaries per batch
# Threads that make a light plan's batches: two made its rays 1.2x as fast on a 2-core machine
# (numpy holds the GIL between its loops); each holds a batch's temporaries, so few. They make
# the batches while the trace runs, one more than themselves ahead of it, so a bake holds a few
# batches' rays whatever its size (every ray of 1M vertices, 3 lights and 256 samples: 28 GB).
PLAN_THREADS = min(2, os.cpu_count() or 1)
# The rays a light bake's tree is sized by (LightPlan.rays_meeting) are counted on those of an
# even sample of the receivers, about this many rays per light: the count only sizes a tree.
# The sample's rays are made for the count alone: 2^16 of them took 8 ms of a 100k-vertex
# bake's 0.1 s. With 2^14 the count was 0.7 % off on the test's 1.3M rays (2^16: 1.3 %).
COUNT_RAYS = 1 << 14


class Tracker:
    """Progress across several native batches. The worker thread calls `run`; the UI thread
    reads `fraction` and may call `cancel` (the native call then raises Cancelled, the tree's
    build too where it was given build_progress)."""

    def __init__(self, progress=None, total=0, build_progress=None):
        self.progress = progress
        self.build_progress = build_progress  # a Progress of its own: a build counts triangles
        self.total = int(total)
        self.base = 0
        self.rays = 0
        self.seconds = 0.0  # time inside native queries (a light bake's: its trace's, rays made included)

    def fraction(self):
        if self.total <= 0:
            return 0.0
        done = self.base + (self.progress.done if self.progress is not None else 0)
        return min(1.0, done / self.total)

    @property
    def mrays_per_s(self):
        return self.rays / self.seconds / 1e6 if self.seconds > 0 else 0.0

    def cancel(self):
        for progress in (self.progress, self.build_progress):
            if progress is not None:
                progress.cancel()

    @property
    def cancelled(self):
        return self.progress is not None and self.progress.cancelled

    def run(self, fn, n, *args, **kwargs):
        if self.progress is not None:
            kwargs["progress"] = self.progress
        start = time.perf_counter()
        result = fn(*args, **kwargs)
        self.seconds += time.perf_counter() - start
        self.base += n
        self.rays += n
        return result


def light_ray_count(vertex_count, lights, samples):
    return vertex_count * samples * len(lights)


class LightPlan:
    """The shadow rays of a light bake, as jobs: one per light and slice of the receivers, of at
    most MAX_RAYS_PER_BATCH rays each. batches() makes them as the trace takes them."""

    def __init__(self, points, normals, lights, samples, seed, method, magnitude):
        self.p = np.asarray(points, np.float64)
        self.nrm = np.asarray(normals, np.float32)  # as the offset reads them: half the bytes to repeat
        self.lights, self.samples, self.seed = lights, samples, seed
        self.method, self.magnitude = method, magnitude
        self.vertex_count, self.light_count = len(self.p), len(lights)
        v = self.vertex_count
        per_batch = max(1, MAX_RAYS_PER_BATCH // samples)
        self.jobs = [(index, light, slice(start, min(v, start + per_batch)))
                     for index, light in enumerate(lights) for start in range(0, v, per_batch)]

    def make(self, job):
        """One job's (traced samples per receiver, weights, live mask, SurfaceRays, skipped)."""
        index, light, sl = job
        return light_batch(light, index, self.p[sl], self.nrm[sl], self.samples, self.seed, self.method,
                           self.magnitude, first=sl.start)

    def batches(self, stop=None):
        """Each job with its rays, (job, traced, weights, live, SurfaceRays, skipped), in the
        plan's order, made on PLAN_THREADS threads with one more batch than the threads begun
        ahead, while the caller traces the one it was handed (numpy and the native query both
        let go of the GIL). stop(), called before each is handed on, may raise (a cancelled job):
        at most those begun ahead are then made."""
        work = iter(self.jobs)
        pool = ThreadPoolExecutor(max_workers=PLAN_THREADS)
        try:
            ahead = deque((job, pool.submit(self.make, job)) for job in islice(work, PLAN_THREADS + 1))
            while ahead:
                job, made = ahead.popleft()
                made = made.result()
                ahead.extend((job, pool.submit(self.make, job)) for job in islice(work, 1))
                if stop is not None:
                    stop()
                yield (job,) + made
        finally:  # a trace that stops (or raises) waits only for the batches already begun
            pool.shutdown(wait=True, cancel_futures=True)

    def rays_meeting(self, lo, hi):
        """About how many of the plan's rays meet the box (lo, hi), the rays a tree over it is
        for: counted on the rays from an even sample of the receivers (COUNT_RAYS per light),
        which have samples of their own, and scaled to every receiver."""
        v = self.vertex_count
        met = 0.0
        for index, light in enumerate(self.lights):
            every = -(-v * distinct_samples(light, self.samples) // COUNT_RAYS)
            pick = slice(0, v, max(1, every))
            rays = light_batch(light, index, self.p[pick], self.nrm[pick], self.samples, self.seed, self.method,
                               self.magnitude)[3]
            met += rays.count_meeting(lo, hi) * v / len(self.p[pick])
        return int(round(met))


def _union(boxes):
    """(lo, hi) holding every box, or None when there is none or one is None (unbounded)."""
    if not boxes or any(b is None for b in boxes):
        return None
    return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)


def _box_of(ray_sets):
    """(lo, hi) holding every segment of the SurfaceRays in `ray_sets`, or None when there is
    none or one is unbounded."""
    return _union([rays.box() for rays in ray_sets if len(rays)])


def light_reach_box(points, normals, lights, method="normal", magnitude=1.0):
    """(lo, hi) holding every segment a light plan from these points (plan_light_rays, same
    arguments) can trace, from the lights' shapes and the points alone, before any ray is
    made; None where some ray is unbounded (a sun) or a point is not finite. bake.py exports
    only the objects that meet it, and the tree leaves out the triangles that do not. Points
    that a light cannot light (lights.may_light) add none of its rays; other rays of weight 0
    are held too, so it can be larger than the box of the traced rays, never smaller."""
    goals = [target_box(light) for light in lights]
    if not goals or any(g is None for g in goals) or len(points) == 0:
        return None
    starts = origin_boxes(points, normals, goals, method, magnitude, [may_light(light, points) for light in lights])
    if starts is None:
        return None
    boxes = [(np.minimum(g[0], o[0]), np.maximum(g[1], o[1])) for g, o in zip(goals, starts) if o is not None]
    if not boxes:
        return None  # no point any light can light: no ray at all
    lo, hi = _union(boxes)
    return padded_box(lo, hi)


def plan_light_rays(points, normals, lights, samples, seed=0, method="normal", magnitude=1.0):
    """The shadow rays of a light bake, as a LightPlan: for each light, `samples` rays per
    point towards it (one where all samples coincide), offset off the surface by `method` at
    the scene's `magnitude`; trace_light_plan makes and traces them. Nothing here depends on
    the scene's triangles, and light_reach_box gives a box holding them all."""
    if not lights:
        raise ValueError("no shadow-casting lights to bake")
    if samples < 1:
        raise ValueError(f"samples per light must be at least 1, got {samples}")
    return LightPlan(points, normals, lights, samples, seed, method, magnitude)


def light_batch(light, index, p, nrm, samples, seed, method, magnitude, first=0):
    """The rays of light number `index` of a bake seeded `seed`, from the receivers p (normals
    nrm), the bake's receivers first to first + len(p) - 1: (traced samples per receiver,
    weights, live mask, SurfaceRays of the live ones, samples skipped)."""
    n = len(p)
    traced = distinct_samples(light, samples)  # identical samples are traced once
    skipped = n * (samples - traced)
    d, tmax, w = light_rays(light, p, traced, seed=seed + 7919 * index, first=first)  # each light its own samples
    segment = light.type != "SUN"
    # One traced sample (a light without size) needs no copies of the points.
    rp = p if traced == 1 else np.repeat(p, traced, axis=0)
    rn = nrm if traced == 1 else np.repeat(nrm, traced, axis=0)
    flat_d = d.reshape(-1, 3)
    goal = rp + flat_d if segment else flat_d
    flat_tmax = tmax.reshape(-1)
    # Rays of weight 0 cannot add light; skip their traversal entirely.
    live = w.reshape(-1) > 0
    dead = int(np.count_nonzero(~live))
    skipped += dead
    if dead:
        rp, rn, goal, flat_tmax = rp[live], rn[live], goal[live], flat_tmax[live]
    rays = prepare_from_surface(rp, rn, goal, segment, flat_tmax, method, magnitude)
    return traced, w.reshape(-1), live, rays, skipped


def trace_light_plan(tree, plan, receiver_ids=None, triangles=None, tracker=None, stop=None, **query):
    """Fraction of light samples that reach each point, averaged over the lights: (V,) float64.
    receiver_ids and triangles: for the "skip own faces" offset (each point's exported vertex).
    stop(): LightPlan.batches'. The tracker's seconds grow by the whole trace's, the making of
    the rays included: it overlaps the native calls, which alone would be a speed no bake has."""
    tracker = tracker or Tracker()
    start, native = time.perf_counter(), tracker.seconds
    total = np.zeros(plan.vertex_count)
    ids = None if receiver_ids is None else np.asarray(receiver_ids, np.int64)
    with closing(plan.batches(stop)) as batches:
        for (_, _, sl), traced, w, live, rays, skipped in batches:
            tracker.base += skipped  # they count as done for progress
            n = sl.stop - sl.start
            free = np.zeros(n * traced, bool)
            if live.any():
                rid = None if ids is None else np.repeat(ids[sl], traced)[live]
                blocked = occluded_prepared(tree, rays, receiver_ids=rid, triangles=triangles, run=tracker.run,
                                            **query)
                free[live] = ~np.asarray(blocked, bool)
            total[sl] += (w * free).reshape(n, traced).sum(axis=1) / traced
    tracker.seconds = native + time.perf_counter() - start
    return total / plan.light_count


class CameraPlan:
    """The lines of sight of a camera bake, made before any tree: which points are in the
    camera's frame and clip range, and per batch their prepared rays towards the camera."""

    def __init__(self, vertex_count, inside):
        self.vertex_count = vertex_count
        self.inside = inside        # indices of the points in frame
        self.batches = []           # (slice into inside, SurfaceRays)

    def box(self):
        """(lo, hi) holding every line of sight, or None when there is none."""
        return _box_of([b[1] for b in self.batches])

    def rays_meeting(self, lo, hi):
        return sum(b[1].sample().count_meeting(lo, hi) for b in self.batches)


def plan_camera_rays(points, normals, params, matrix_world, method="normal", magnitude=1.0):
    """The lines of sight of a camera bake, as a CameraPlan: from each point inside the frame
    and clip range towards the camera (up to the clip_start plane, which the render never sees
    past), offset off the surface by `method` at the scene's `magnitude`."""
    p = np.asarray(points, np.float64)
    idx = np.nonzero(cam.in_frame(params, matrix_world, p))[0]
    plan = CameraPlan(len(p), idx)
    if idx.size == 0:
        return plan
    rot, loc = cam.rotation_location(matrix_world)
    forward = rot @ np.array([0.0, 0.0, -1.0])
    q = p[idx]
    depth = (q - loc) @ forward
    if params.type == "ORTHO":
        target = q - forward * depth[:, None]
    else:
        target = np.broadcast_to(loc, q.shape)
    tmax = 1.0 - params.clip_start / depth
    n = np.asarray(normals, np.float64)[idx]
    for start in range(0, idx.size, MAX_RAYS_PER_BATCH):
        sl = slice(start, min(idx.size, start + MAX_RAYS_PER_BATCH))
        plan.batches.append((sl, prepare_from_surface(q[sl], n[sl], target[sl], True, tmax[sl], method, magnitude)))
    return plan


def trace_camera_plan(tree, plan, receiver_ids=None, triangles=None, tracker=None, **query):
    """1 where a point of the plan is in frame with an unblocked line of sight, else 0: (V,)."""
    tracker = tracker or Tracker()
    out = np.zeros(plan.vertex_count)
    ids = None if receiver_ids is None else np.asarray(receiver_ids, np.int64)[plan.inside]
    for sl, rays in plan.batches:
        blocked = occluded_prepared(tree, rays, receiver_ids=None if ids is None else ids[sl], triangles=triangles,
                                    run=tracker.run, **query)
        out[plan.inside[sl]] = (~np.asarray(blocked, bool)).astype(np.float64)
    return out


def camera_visibility(tree, points, normals, params, matrix_world, method="normal",
                      receiver_ids=None, triangles=None, tracker=None, magnitude=None, **query):
    """1 where a point is inside the camera's frame and clip range and its line of sight to
    the camera (up to the clip_start plane, which the render never sees past) is unblocked.
    magnitude: the scene's, for the "normal" offset (default: from the tree's bounds)."""
    if magnitude is None:
        magnitude = scene_magnitude(tree, np.asarray(points, np.float64))
    plan = plan_camera_rays(points, normals, params, matrix_world, method, magnitude)
    return trace_camera_plan(tree, plan, receiver_ids, triangles, tracker, **query)


def cast_camera(tree, params, matrix_world, object_of_triangle=None, tracker=None, **query):
    """Closest hit per pixel: depth (H,W) float32 (inf on a miss, measured along the view axis),
    object index (H,W) int32 (-1 on a miss), triangle (H,W) int32. Row 0 is the bottom row."""
    tracker = tracker or Tracker()
    o, d, tmin, tmax = cam.camera_rays(params, matrix_world)
    w, h = params.size
    hits = tracker.run(tree.intersect, len(o), o, d, tmin=tmin, tmax=tmax, **query)
    prim = hits.prim.reshape(h, w)
    depth = np.where(prim >= 0, hits.t.reshape(h, w), np.inf).astype(np.float32)
    if object_of_triangle is not None and len(object_of_triangle):
        obj = np.where(prim >= 0, np.asarray(object_of_triangle)[np.maximum(prim, 0)], -1).astype(np.int32)
    else:
        obj = np.full((h, w), -1, np.int32)
    return depth, obj, prim
