# SPDX-License-Identifier: GPL-3.0-or-later
"""Ray sets per scene: camera (coherent), shadow segments to a point and an area light, random.

Shadow rays start on surface points (area-weighted samples) and end at the light: direction =
light - origin, tmax = 1. The origin must leave the surface or a robust engine hits the source
triangle at t = 0; OFFSETS are the strategies the benchmark compares.
"""
from dataclasses import dataclass, field

import numpy as np


@dataclass
class RaySet:
    name: str              # camera, shadow_point, shadow_area, random
    query: str             # "intersect" (closest hit) or "occluded"
    O: np.ndarray          # float32 (n,3)
    D: np.ndarray          # float32 (n,3)
    tmin: float = 0.0
    tmax: float = float("inf")
    source: np.ndarray = None   # shadow rays: the triangle the origin lies on
    surface: np.ndarray = None  # shadow rays: the exact surface point (float64) before the offset
    light: np.ndarray = None    # shadow rays: the exact end point (float64)
    meta: dict = field(default_factory=dict)

    def __len__(self):
        return len(self.O)


def camera(view, count):
    side = max(1, int(round(np.sqrt(count))))
    eye, target, up = view["eye"], view["target"], view["up"]
    f = target - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    half = np.tan(np.radians(view["fov"]) / 2)
    px = (np.arange(side) + 0.5) / side * 2 - 1
    X, Y = np.meshgrid(px, -px)  # row-major scanlines, top row first: neighbours are coherent
    D = f + half * (X[..., None] * r + Y[..., None] * u)
    D = D.reshape(-1, 3)
    O = np.broadcast_to(eye, D.shape)
    return RaySet("camera", "intersect", np.ascontiguousarray(O, np.float32), np.ascontiguousarray(D, np.float32))


def random_rays(V, count, seed=1):
    rng = np.random.default_rng(seed)
    lo, hi = V.min(0).astype(np.float64), V.max(0).astype(np.float64)
    O = lo + (hi - lo) * rng.random((count, 3))
    D = rng.standard_normal((count, 3))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    return RaySet("random", "intersect", O.astype(np.float32), D.astype(np.float32))


def surface_samples(V, T, count, seed=2):
    """Area-weighted points on non-degenerate triangles: (points float64, triangle, unit normal)."""
    rng = np.random.default_rng(seed)
    a, b, c = (V[T[:, k]].astype(np.float64) for k in range(3))
    n = np.cross(b - a, c - a)
    area = np.linalg.norm(n, axis=1)
    p = area / area.sum()
    tri = rng.choice(len(T), size=count, p=p)
    r1, r2 = rng.random(count), rng.random(count)
    s = np.sqrt(r1)
    w0, w1, w2 = 1 - s, s * (1 - r2), s * r2
    P = w0[:, None] * a[tri] + w1[:, None] * b[tri] + w2[:, None] * c[tri]
    N = n[tri] / area[tri, None]
    return P, tri, N


def _offset_rtg(P, N):
    """Ray Tracing Gems ch. 6 (Waechter and Binder): move by integer ULPs scaled with the normal,
    and by a small fixed amount near the origin where ULPs are tiny."""
    origin, float_scale, int_scale = 1.0 / 32.0, 1.0 / 65536.0, 256.0
    p = P.astype(np.float32)
    n = N.astype(np.float32)
    of_i = (int_scale * n).astype(np.int32)
    bits = p.view(np.int32)
    moved = np.where(p < 0, bits - of_i, bits + of_i).astype(np.int32).view(np.float32)
    return np.where(np.abs(p) < origin, p + float_scale * n, moved).astype(np.float32)


OFFSETS = ("rtg", "eps", "none")


def offset_origins(P, N, strategy, extent):
    if strategy == "rtg":
        return _offset_rtg(P, N)
    if strategy == "eps":
        return (P + N * (1e-4 * extent)).astype(np.float32)
    if strategy == "none":
        return P.astype(np.float32)
    raise ValueError(f"unknown offset strategy {strategy!r}; known: {', '.join(OFFSETS)}")


def shadow(V, T, view, count, light="point", offset="rtg", seed=3):
    extent = float(np.max(V.max(0) - V.min(0)))
    P, tri, N = surface_samples(V, T, count, seed)
    rng = np.random.default_rng(seed + 100)
    if light == "point":
        L = np.broadcast_to(view["point_light"], P.shape).astype(np.float64)
    elif light == "area":
        s, t = rng.random(count) - 0.5, rng.random(count) - 0.5
        L = view["area_center"] + s[:, None] * view["area_u"] + t[:, None] * view["area_v"]
    else:
        raise ValueError(f"unknown light {light!r}")
    # offset to the side of the surface that faces the light
    side = np.sign(np.einsum("ij,ij->i", L - P, N))
    side[side == 0] = 1
    O = offset_origins(P, N * side[:, None], offset, extent)
    D = (L.astype(np.float32) - O).astype(np.float32)
    return RaySet(f"shadow_{light}", "occluded", O, D, tmin=0.0, tmax=1.0, source=tri, surface=P, light=L,
                  meta={"offset": offset})


def standard_sets(scene, count, offset="rtg"):
    """The four ray sets of the benchmark for one scene."""
    return [camera(scene.view, count),
            shadow(scene.V, scene.T, scene.view, count, "point", offset),
            shadow(scene.V, scene.T, scene.view, count, "area", offset),
            random_rays(scene.V, count)]
