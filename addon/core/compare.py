# SPDX-License-Identifier: GPL-3.0-or-later
"""The headless test mode: the same rays through sightline_kd and embreex, side by side.

Speed is measured in one process on the same rays, one thread each (one embreex call runs on
one thread): warm up once, then the median of `repeats` runs.
"""
import statistics
import time

import numpy as np

T_TOLERANCE = 1e-4  # relative depth difference that counts as a disagreement


def load_embreex():
    try:
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh
    except ImportError as ex:
        raise RuntimeError("embreex is not importable in this Python, so there is nothing to compare "
                           "with; install it (pip install embreex) into Blender's Python or the bpy venv") from ex
    return rtcore_scene, TriangleMesh


def _median_seconds(fn, repeats):
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def compare(tree, vertices, triangles, camera=None, shadow=None, algorithm="ta_b", repeats=5):
    """camera: (origins, directions, tmin, tmax) closest-hit rays; shadow: (origins, directions,
    tmax) occlusion rays starting at t = 0. Returns the report dict."""
    rtcore_scene, TriangleMesh = load_embreex()
    start = time.perf_counter()
    scene = rtcore_scene.EmbreeScene()
    if len(triangles):
        TriangleMesh(scene, np.ascontiguousarray(vertices, np.float32), np.ascontiguousarray(triangles, np.int32))
    report = {"rays": 0, "disagreements": 0, "camera_rays": 0, "camera_disagreements": 0,
              "shadow_rays": 0, "shadow_disagreements": 0}
    ours_s = theirs_s = 0.0
    if camera is not None and len(camera[0]):
        o, d, tmin, tmax = camera
        o = np.ascontiguousarray(o, np.float32)
        d = np.ascontiguousarray(d, np.float32)
        # Embree's tnear is fixed at 0: move the origin to tmin instead.
        o_e = np.ascontiguousarray(o + np.float32(tmin) * d, np.float32)
        far = np.full(len(o), tmax - tmin, np.float32)
        ours = tree.intersect(o, d, tmin=tmin, tmax=tmax, algorithm=algorithm, threads=1)
        theirs = scene.run(o_e, d, dists=far.copy(), output=1)
        hit_a = ours.prim >= 0
        hit_b = theirs["primID"] >= 0
        t_b = theirs["tfar"] + np.float32(tmin)
        both = hit_a & hit_b
        depth_off = np.zeros(len(o), bool)
        depth_off[both] = np.abs(ours.t[both] - t_b[both]) > T_TOLERANCE * np.maximum(1.0, np.abs(t_b[both]))
        bad = int(np.count_nonzero((hit_a != hit_b) | depth_off))
        report.update(camera_rays=len(o), camera_disagreements=bad)
        ours_s += _median_seconds(lambda: tree.intersect(o, d, tmin=tmin, tmax=tmax, algorithm=algorithm,
                                                         threads=1), repeats)
        theirs_s += _median_seconds(lambda: scene.run(o_e, d, dists=far.copy()), repeats)
    if shadow is not None and len(shadow[0]):
        o, d, tmax = shadow
        o = np.ascontiguousarray(o, np.float32)
        d = np.ascontiguousarray(d, np.float32)
        far = np.ascontiguousarray(np.broadcast_to(np.asarray(tmax, np.float32), (len(o),)))
        ours = tree.occluded(o, d, tmin=0.0, tmax=far, algorithm=algorithm, threads=1)
        theirs = scene.run(o, d, dists=far.copy(), query="OCCLUDED") == 0
        bad = int(np.count_nonzero(np.asarray(ours, bool) != theirs))
        report.update(shadow_rays=len(o), shadow_disagreements=bad)
        ours_s += _median_seconds(lambda: tree.occluded(o, d, tmin=0.0, tmax=far, algorithm=algorithm, threads=1),
                                  repeats)
        theirs_s += _median_seconds(lambda: scene.run(o, d, dists=far.copy(), query="OCCLUDED"), repeats)
    rays = report["camera_rays"] + report["shadow_rays"]
    report["rays"] = rays
    report["disagreements"] = report["camera_disagreements"] + report["shadow_disagreements"]
    report["disagreement_fraction"] = report["disagreements"] / rays if rays else 0.0
    report["sightline_mrays_per_s"] = rays / ours_s / 1e6 if ours_s > 0 else 0.0
    report["embreex_mrays_per_s"] = rays / theirs_s / 1e6 if theirs_s > 0 else 0.0
    report["sightline_query_seconds"] = ours_s
    report["embreex_query_seconds"] = theirs_s
    report["algorithm"] = algorithm
    report["exact_edges"] = bool(tree.options["exact_edges"])  # what the tree was built with
    report["threads"] = 1
    report["repeats"] = repeats
    report["seconds"] = time.perf_counter() - start
    return report


def merge(reports):
    """One report from several (for example camera rays and shadow rays over different trees)."""
    out = {}
    for key in ("rays", "disagreements", "camera_rays", "camera_disagreements", "shadow_rays",
                "shadow_disagreements", "sightline_query_seconds", "embreex_query_seconds", "seconds"):
        out[key] = sum(r[key] for r in reports)
    rays = out["rays"]
    out["disagreement_fraction"] = out["disagreements"] / rays if rays else 0.0
    ours, theirs = out["sightline_query_seconds"], out["embreex_query_seconds"]
    out["sightline_mrays_per_s"] = rays / ours / 1e6 if ours > 0 else 0.0
    out["embreex_mrays_per_s"] = rays / theirs / 1e6 if theirs > 0 else 0.0
    for key in ("algorithm", "exact_edges", "threads", "repeats"):
        out[key] = reports[0][key] if reports else None
    return out


def vertex_normals(vertices, triangles):
    """Angle-weighted vertex normals of a triangle soup, as Blender computes them (zero for
    unused vertices). Area weights would let the big side faces of a cylinder swamp its cap, so
    that a rim vertex's normal offset no longer leaves the cap's plane."""
    v = np.asarray(vertices, np.float64)
    t = np.asarray(triangles, np.int64)
    n = np.zeros_like(v)
    if len(t):
        p = v[t]  # (m, 3 corners, 3)
        face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        length = np.linalg.norm(face, axis=1, keepdims=True)
        face = np.where(length > 0, face / np.where(length > 0, length, 1), 0.0)
        for k in range(3):
            e1 = p[:, (k + 1) % 3] - p[:, k]
            e2 = p[:, (k + 2) % 3] - p[:, k]
            cos = np.einsum("ij,ij->i", e1, e2) / np.maximum(
                np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1), 1e-300)
            angle = np.arccos(np.clip(cos, -1.0, 1.0))
            np.add.at(n, t[:, k], face * angle[:, None])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.where(length > 0, n / np.where(length > 0, length, 1), 0.0)
