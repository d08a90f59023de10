# SPDX-License-Identifier: GPL-3.0-or-later
"""Per-vertex light and camera visibility over a built tree (pure numpy, no bpy)."""
import os
import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from itertools import islice

import numpy as np

from . import camera as cam
from .lights import distinct_samples, light_rays, target_box
from .offset import occluded_prepared, origin_boxes, padded_box, prepare_from_surface, scene_magnitude

MAX_RAYS_PER_BATCH = 1 << 20  # bounds memory: ~200 MB of float64 temporaries per batch
# Threads that make a light plan's batches: two made its rays 1.2x as fast on a 2-core machine
# (numpy holds the GIL between its loops); each holds a batch's temporaries, so few.
PLAN_THREADS = min(2, os.cpu_count() or 1)
# A light plan keeps the rays of at most this many samples (37 bytes each, 1.2 GB); a larger
# bake makes the rest again as it traces them, so that its memory stops growing with the
# samples and the mesh (1M vertices, 3 lights and 256 samples would hold 28 GB) at the cost of
# making those rays twice. A 491k-vertex bake of two lights at 64 samples (63M rays, `python
# -m bench.bake_large --samples 64`) peaked at 3.6 GB in 18 s holding every ray, at 2.6 GB in
# 24 s with this budget (1.9 GB in 28 s with half of it).
KEEP_RAYS = 1 << 25


class Tracker:
    """Progress across several native batches. The worker thread calls `run`; the UI thread
    reads `fraction` and may call `cancel` (the native call then raises Cancelled, the tree's
    build too where it was given build_progress)."""

    def __init__(self, progress=None, total=0, build_progress=None):
        self.progress = progress
        self.build_progress = build_progress  # a Progress of its own: a build counts triangles
        self.total = int(total)
        # What the job does before its traces, where that takes a while ("making rays"), and
        # how far it is: fraction() reports that stage while it lasts, then the traced rays.
        self.stage = ""
        self.stage_done = 0.0
        self.base = 0
        self.rays = 0
        self.seconds = 0.0  # time inside native queries

    def fraction(self):
        if self.stage:
            return min(1.0, self.stage_done)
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
    """The shadow rays of a light bake, made before any tree: one _LightBatch per light and
    slice of the receivers. A batch keeps its rays while the plan holds fewer than KEEP_RAYS;
    the others are made again as they are traced (trace_light_plan)."""

    def __init__(self, vertex_count, light_count, samples, make):
        self.vertex_count, self.light_count, self.samples = vertex_count, light_count, samples
        self.make = make    # _LightBatch.job -> (traced, weights, live mask, SurfaceRays, skipped)
        self.batches = []   # _LightBatch, in the receivers' and lights' order
        self.skipped = 0    # identical and weight-0 samples: done without a ray, for progress

    def rays_meeting(self, lo, hi):
        """How many of the plan's rays meet the box (lo, hi): the rays a tree over it is for."""
        return sum(b.sample.count_meeting(lo, hi) for b in self.batches)

    def rays(self, batch):
        """A batch's (weights, live mask, SurfaceRays): kept, or made again (the same rays)."""
        if batch.kept is not None:
            return batch.kept
        _, w, live, rays, _ = self.make(batch.job)
        return w, live, rays


class _LightBatch:
    """One light's rays from one slice of the receivers: what a plan keeps of them."""

    def __init__(self, job, traced, w, live, rays, skipped, keep):
        self.job, self.traced, self.skipped = job, traced, skipped  # job: (light index, light, slice)
        self.sample = rays.sample()  # for rays_meeting
        self.kept = (w, live, rays) if keep else None

    @property
    def sl(self):
        """The receivers' slice."""
        return self.job[2]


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
    only the objects that meet it, and the tree leaves out the triangles that do not. It
    holds the rays of weight 0 too, which a plan does not trace, so it can be larger than
    the box of the traced rays, never smaller."""
    goals = [target_box(light) for light in lights]
    if not goals or any(g is None for g in goals):
        return None
    starts = origin_boxes(points, normals, goals, method, magnitude)
    if starts is None:
        return None
    boxes = [(np.minimum(g[0], o[0]), np.maximum(g[1], o[1])) for g, o in zip(goals, starts)]
    lo, hi = _union(boxes)
    return padded_box(lo, hi)


def plan_light_rays(points, normals, lights, samples, seed=0, method="normal", magnitude=1.0, step=None):
    """The shadow rays of a light bake, as a LightPlan: for each light, `samples` rays per
    point towards it (one where all samples coincide), offset off the surface by `method` at
    the scene's `magnitude`; trace them with trace_light_plan. Nothing here depends on the
    scene's triangles, and light_reach_box gives a box holding them all without making them.
    step(done, total), called after each of its `total` batches, may raise to abandon the plan
    (a cancelled job): at most PLAN_THREADS more batches are then made."""
    if not lights:
        raise ValueError("no shadow-casting lights to bake")
    if samples < 1:
        raise ValueError(f"samples per light must be at least 1, got {samples}")
    p = np.asarray(points, np.float64)
    nrm = np.asarray(normals, np.float64)
    v = len(p)
    receivers_per_batch = max(1, MAX_RAYS_PER_BATCH // samples)
    jobs = [(index, light, slice(start, min(v, start + receivers_per_batch)))
            for index, light in enumerate(lights) for start in range(0, v, receivers_per_batch)]

    def make(job):
        index, light, sl = job
        return light_batch(light, index, p[sl], nrm[sl], samples, seed, method, magnitude)

    plan = LightPlan(v, len(lights), samples, make)
    # Which batches keep their rays: the first ones, up to KEEP_RAYS rays at most.
    keep, held = [], 0
    for _, light, sl in jobs:
        held += (sl.stop - sl.start) * distinct_samples(light, samples)
        keep.append(held <= KEEP_RAYS)

    def batch(job, kept):
        traced, w, live, rays, skipped = make(job)
        return _LightBatch(job, traced, w, live, rays, skipped, kept)

    # numpy lets go of the GIL inside its loops, so batches made on several threads overlap.
    # They are taken in the plan's order (the same rays as one thread makes), with one more
    # than the threads begun ahead: after a step raises, at most those are made.
    work = zip(jobs, keep)
    with ThreadPoolExecutor(max_workers=PLAN_THREADS) as pool:
        ahead = deque(pool.submit(batch, *w) for w in islice(work, PLAN_THREADS + 1))
        while ahead:
            made = ahead.popleft().result()
            plan.skipped += made.skipped
            plan.batches.append(made)
            if step is not None:
                step(len(plan.batches), len(jobs))
            ahead.extend(pool.submit(batch, *w) for w in islice(work, 1))
    return plan


def light_batch(light, index, p, nrm, samples, seed, method, magnitude):
    """The rays of light number `index` of a bake seeded `seed`, from the receivers p (normals
    nrm): (traced samples per receiver, weights, live mask, SurfaceRays of the live ones,
    samples skipped)."""
    n = len(p)
    traced = distinct_samples(light, samples)  # identical samples are traced once
    skipped = n * (samples - traced)
    d, tmax, w = light_rays(light, p, traced, seed=seed + 7919 * index)  # each light its own samples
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


def trace_light_plan(tree, plan, receiver_ids=None, triangles=None, tracker=None, **query):
    """Fraction of light samples that reach each point, averaged over the lights: (V,) float64.
    receiver_ids and triangles: for the "skip own faces" offset (each point's exported vertex)."""
    tracker = tracker or Tracker()
    tracker.base += plan.skipped  # they count as done for progress
    total = np.zeros(plan.vertex_count)
    ids = None if receiver_ids is None else np.asarray(receiver_ids, np.int64)
    for batch in plan.batches:
        sl, traced = batch.sl, batch.traced
        w, live, rays = plan.rays(batch)
        n = sl.stop - sl.start
        free = np.zeros(n * traced, bool)
        if live.any():
            rid = None if ids is None else np.repeat(ids[sl], traced)[live]
            blocked = occluded_prepared(tree, rays, receiver_ids=rid, triangles=triangles, run=tracker.run, **query)
            free[live] = ~np.asarray(blocked, bool)
        total[sl] += (w * free).reshape(n, traced).sum(axis=1) / traced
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
