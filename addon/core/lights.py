# SPDX-License-Identifier: GPL-3.0-or-later
"""Shadow rays from receiver points to light samples, for Blender's light types.

Each light yields, per receiver, S rays (direction, tmax) and a weight in [0, 1] per ray
(spot cone and blend, the back of an area light). Visibility from one light is
sum(weight * unblocked) / S; a vertex outside a spot cone therefore gets 0.
"""
from dataclasses import dataclass

import numpy as np

from . import sampling

SHAPES = ("SQUARE", "RECTANGLE", "DISK", "ELLIPSE")


@dataclass(frozen=True)
class LightParams:
    type: str                      # POINT, SPOT, SUN, AREA
    matrix_world: tuple            # 4x4, rows
    radius: float = 0.0            # POINT / SPOT: shadow_soft_size
    spot_size: float = np.pi / 4   # full cone angle
    spot_blend: float = 0.15
    angle: float = 0.0             # SUN: angular diameter
    shape: str = "SQUARE"          # AREA
    size: float = 1.0
    size_y: float = 1.0
    name: str = ""

    def __post_init__(self):
        if self.type not in ("POINT", "SPOT", "SUN", "AREA"):
            raise ValueError(f"light {self.name!r}: type {self.type!r} is not supported")
        if self.type == "AREA" and self.shape not in SHAPES:
            raise ValueError(f"light {self.name!r}: area shape {self.shape!r} is not supported")
        if np.asarray(self.matrix_world).shape != (4, 4):
            raise ValueError(f"light {self.name!r}: matrix_world must be 4x4")


def distinct_samples(light, samples):
    """How many of a light's `samples` differ: a point or spot without size and a sun without
    angle send every sample along the same ray, so one is enough (the same visibility)."""
    if light.type in ("POINT", "SPOT") and light.radius == 0.0:
        return 1
    if light.type == "SUN" and light.angle == 0.0:
        return 1
    return samples


def _axis(m):
    """The direction a light points in, from its matrix (rows): its local -Z, not normalised."""
    return m[:3, :3] @ np.array([0.0, 0.0, -1.0])


def _area_size(light):
    """An area light's size along its local X and Y (a square and a disk have one size)."""
    return light.size, light.size if light.shape in ("SQUARE", "DISK") else light.size_y


def _area_corners(light, m):
    """The world corners (4, 3) of an area light's square; a disk or an ellipse lies inside
    it, and the matrix maps the square to a parallelogram that holds the shape's image."""
    sx, sy = (abs(size) / 2.0 for size in _area_size(light))
    return (np.array([[x, y, 0.0, 1.0] for x in (-sx, sx) for y in (-sy, sy)]) @ m.T)[:, :3]


def target_box(light):
    """(lo, hi) float64 holding every point light_rays can aim a ray at on this light (a
    sampled point on its shape), or None for a sun, whose rays have no end. With the light's
    shape alone, before any ray: bake.py culls the export with it (visibility.light_reach_box)."""
    m = np.asarray(light.matrix_world, np.float64)
    center = m[:3, 3]
    if light.type == "SUN":
        return None
    if light.type in ("POINT", "SPOT"):
        # center + x t1 + y t2 with (x, y) on a disk of the radius and t1, t2 unit and
        # orthogonal: within the radius of the centre on every axis.
        reach = np.full(3, abs(light.radius))
        return center - reach, center + reach
    corners = _area_corners(light, m)  # AREA
    return corners.min(axis=0), corners.max(axis=0)


def may_light(light, points):
    """A bool per point, false where every ray light_rays makes from it has weight 0: outside
    a spot's cone by more than its radius can bend a ray, or behind an area light's every
    point; None where any point may be lit (a sun, a point light). From the light's shape
    alone: light_reach_box leaves such points' rays out of its box."""
    m = np.asarray(light.matrix_world, np.float64)
    axis = _axis(m)
    p = np.asarray(points, np.float64)
    if light.type == "SPOT":
        # A ray's weight is above 0 only if the angle between p - target and the axis is below
        # half the cone; the target lies within the radius of the centre, which turns p - target
        # from p - centre by at most bend = asin(radius / |p - centre|). So a point is dark where
        # the angle of p - centre is at least half + bend (at most pi), where its cosine is at
        # most cos(half + bend) = cos(half) cos(bend) - sin(half) sin(bend).
        u = p - m[:3, 3]
        length = np.sqrt(np.einsum("ij,ij->i", u, u))
        half = light.spot_size / 2.0
        with np.errstate(invalid="ignore", divide="ignore"):
            cos_u = (u @ (axis / np.linalg.norm(axis))) / length
            sin_bend = np.minimum(abs(light.radius) / length, 1.0)
            edge = np.cos(half) * np.sqrt(1.0 - sin_bend * sin_bend) - np.sin(half) * sin_bend
        # 1e-9 is far above the rounding of these cosines and of the rays' own test.
        return ~(cos_u < edge - 1e-9)  # NaN (a point at the centre): may be lit
    if light.type == "AREA":
        # Lit from the emitting face only: d . axis < 0 for some target, and d . axis is linear
        # in the target, which lies in the parallelogram of the square's corners.
        corners = _area_corners(light, m)
        nearest = float((corners @ axis).min()) - p @ axis
        margin = 1e-9 * float(np.abs(axis).sum()) * (float(np.abs(corners).max()) + float(np.abs(p).max()))
        return ~(nearest >= margin)  # NaN: may be lit
    return None


def _basis_around(axis):
    """Two unit vectors orthogonal to each row of `axis` (unit, (V,3)) and to each other."""
    helper = np.where(np.abs(axis[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    t1 = np.cross(axis, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(axis, t1)
    return t1, t2


def light_rays(light, points, samples, seed=0, first=0):
    """Rays from `points` (V,3 float64) towards the light; the points are receivers first to
    first + V - 1 of the bake (sampling.rotations).

    Returns (directions (V,S,3) float64, tmax (V,S), weight (V,S)). For lights at a finite
    position the direction is target - point and tmax = 1 (the segment); for SUN it is a unit
    direction and tmax = inf.
    """
    p = np.asarray(points, np.float64)
    v = len(p)
    m = np.asarray(light.matrix_world, np.float64)
    weight = np.ones((v, samples))
    center = m[:3, 3]
    axis = _axis(m)

    if light.type in ("POINT", "SPOT") and light.radius == 0.0:
        # A point without size: every sample aims at the centre (what the disk below gives
        # with radius 0, without building a basis or drawing samples per receiver).
        d = np.broadcast_to(center - p[:, None, :], (v, samples, 3)).copy()
        if light.type == "SPOT":
            weight = weight * _spot_weight(light, m, -d)[...]
        return d, np.ones((v, samples)), weight

    pattern = sampling.stratified_square(samples, seed)
    uv = sampling.shifted(pattern, sampling.rotations(v, seed, first))
    if light.type == "SUN":
        axis_n = axis / np.linalg.norm(axis)
        to_light = -axis_n
        local = sampling.square_to_cone(uv, max(light.angle, 0.0) / 2.0)
        t1, t2 = _basis_around(to_light[None, :])
        d = local[..., :1] * t1 + local[..., 1:2] * t2 + local[..., 2:3] * to_light
        return d, np.full((v, samples), np.inf), weight

    if light.type in ("POINT", "SPOT"):
        to_center = center - p
        dist = np.linalg.norm(to_center, axis=1, keepdims=True)
        safe = np.where(dist > 0, dist, 1.0)
        n = np.where(dist > 0, to_center / safe, np.array([[0, 0, 1.0]]))
        t1, t2 = _basis_around(n)
        disk = sampling.square_to_disk(uv) * light.radius
        # The sphere light seen from the receiver is a disk facing it: the target is
        # center + disk_x t1 + disk_y t2, and d = target - p, one axis at a time (the same
        # operations, in the same order, as on whole (V,S,3) arrays, at a third of the time).
        d = np.empty((v, samples, 3))
        for k in range(3):
            dk = disk[..., 0] * t1[:, k:k + 1]
            dk += center[k]
            dk += disk[..., 1] * t2[:, k:k + 1]
            dk -= p[:, k:k + 1]
            d[..., k] = dk
        if light.type == "SPOT":
            weight = weight * _spot_weight(light, m, -d)[...]
        return d, np.ones((v, samples)), weight

    # AREA: the shape in the light's local XY plane, scaled by the object's matrix.
    if light.shape in ("DISK", "ELLIPSE"):
        local = sampling.square_to_disk(uv) * 0.5
    else:
        local = uv - 0.5
    sx, sy = _area_size(light)
    local_pts = np.empty((v * samples, 4))
    np.multiply(local[..., 0].reshape(-1), sx, out=local_pts[:, 0])
    np.multiply(local[..., 1].reshape(-1), sy, out=local_pts[:, 1])
    local_pts[:, 2] = 0.0
    local_pts[:, 3] = 1.0
    # One product of (V*S, 4) rows: numpy's stacked (V, S, 4) product made one small one per
    # receiver (the same values).
    targets = (local_pts @ m.T).reshape(v, samples, 4)
    d = np.empty((v, samples, 3))
    for k in range(3):
        np.subtract(targets[..., k], p[:, k:k + 1], out=d[..., k])
    # One-sided: only points in front of the emitting (-Z) face receive light, where
    # -d . axis > 0, which is d . axis < 0 exactly (negation commutes with the rounding).
    front = np.einsum("vsk,k->vs", d, axis) < 0
    return d, np.ones((v, samples)), weight * front


def _spot_weight(light, m, from_light):
    """Blender's spot cone: 0 outside spot_size/2, smoothstep over the blend band inside."""
    axis = _axis(m)
    axis = axis / np.linalg.norm(axis)
    length = np.linalg.norm(from_light, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_a = np.einsum("vsk,k->vs", from_light, axis) / length
    cos_a = np.nan_to_num(cos_a, nan=1.0)
    cos_half = np.cos(light.spot_size / 2.0)
    smooth = (1.0 - cos_half) * light.spot_blend
    t = cos_a - cos_half
    w = (t > 0).astype(np.float64)
    if smooth > 0:
        x = np.clip(t / smooth, 0.0, 1.0)
        w = w * (x * x * (3.0 - 2.0 * x))
    return w
