# SPDX-License-Identifier: GPL-3.0-or-later
"""The float64 oracle and the error measures of the speed-against-error table.

Two oracles:
- brute(): every triangle tested in double (bench/embree_harness/oracle.cpp) on a sample of
  rays; each verdict says whether it is certain. "intended" shadow rays start at the exact
  surface point (float64, before any offset) and skip the source triangle: they measure what
  an offset strategy costs in wrong shadows.
- claimed(): recompute in double only the triangle an engine claims, for every ray: is it
  really hit, and how far off is t.
nearest_hit() turns the engines' claims into the nearest surface each ray surely meets, which
a closest-hit engine must not pass (a leak); where the engines differ it asks exact arithmetic.
"""
import os
import subprocess
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from .engines import BIN

CERTAIN, POSSIBLE, NEAREST_UNSURE, SHARED = 1, 2, 4, 8


@dataclass
class Verdict:
    idx: np.ndarray   # which rays of the set (the sample)
    t: np.ndarray     # nearest possible hit (float64), inf if none
    prim: np.ndarray
    flag: np.ndarray

    @property
    def hit(self):
        """A hit is certain: one triangle surely, or two or more meeting at the nearest t."""
        return (self.flag & CERTAIN).astype(bool) | (self.flag & SHARED).astype(bool)

    @property
    def miss(self):
        return (self.flag & POSSIBLE) == 0

    @property
    def ambiguous(self):
        return ~self.hit & ~self.miss


def brute(folder, rays, idx, intended=False, threads=0):
    if intended:
        O = rays.surface[idx].astype(np.float64)
        D = rays.light[idx] - O
        skip = rays.source[idx].astype(np.int32)
    else:
        O = rays.O[idx].astype(np.float64)
        D = rays.D[idx].astype(np.float64)
        skip = None
    n = len(idx)
    np.ascontiguousarray(O).tofile(os.path.join(folder, "oO.f64"))
    np.ascontiguousarray(D).tofile(os.path.join(folder, "oD.f64"))
    np.full(n, float(np.float32(rays.tmin)) if not intended else 0.0).tofile(os.path.join(folder, "otmin.f64"))
    np.full(n, float(np.float32(rays.tmax))).tofile(os.path.join(folder, "otmax.f64"))
    skip_path = os.path.join(folder, "oskip.i32")
    if skip is not None:
        skip.tofile(skip_path)
    elif os.path.exists(skip_path):
        os.remove(skip_path)
    subprocess.run([os.path.join(BIN, "oracle"), folder, rays.query, str(threads)], check=True)
    return Verdict(idx, np.fromfile(os.path.join(folder, "oracle_t.f64"), np.float64),
                   np.fromfile(os.path.join(folder, "oracle_prim.i32"), np.int32),
                   np.fromfile(os.path.join(folder, "oracle_flag.u8"), np.uint8))


def claimed(V, T, rays, prim):
    """For rays with prim >= 0: (t64, valid). valid says the claimed triangle is hit in double,
    allowing the hit point to lie off its edge by float32 rounding (16 ulps of the coordinates):
    a float32 engine may rightly pick either triangle of an edge that the ray grazes."""
    sel = np.nonzero(prim >= 0)[0]
    t64 = np.full(len(prim), np.nan)
    valid = np.ones(len(prim), bool)
    if len(sel) == 0:
        return t64, valid
    tri = T[prim[sel]]
    a, b, c = (V[tri[:, k]].astype(np.float64) for k in range(3))
    o = rays.O[sel].astype(np.float64)
    d = rays.D[sel].astype(np.float64)
    e1, e2 = b - a, c - a
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        tv = o - a
        q = np.cross(tv, e1)
        u = np.einsum("ij,ij->i", tv, p) * inv
        v = np.einsum("ij,ij->i", d, q) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        w = 1 - u - v
        # distance outside each edge in world units: -barycentric * the height over that edge
        twice_area = np.linalg.norm(np.cross(e1, e2), axis=1)
        heights = [twice_area / np.linalg.norm(c - b, axis=1), twice_area / np.linalg.norm(c - a, axis=1),
                   twice_area / np.linalg.norm(b - a, axis=1)]
        outside = np.max([np.maximum(-w, 0) * heights[0], np.maximum(-u, 0) * heights[1],
                          np.maximum(-v, 0) * heights[2]], axis=0)
        x = o + t[:, None] * d
        scale = np.maximum(np.abs(x).max(1), np.abs(o).max(1))
        ok = (outside <= 16 * 2.0 ** -24 * scale) & np.isfinite(t)
    t64[sel] = t
    valid[sel] = ok
    return t64, valid


def exact_hit_t(V, T, o, d, prim, tmin=0.0, tmax=float("inf")):
    """The t (a Fraction) at which the ray o + t d meets triangle `prim` in exact arithmetic, or
    None where it misses: the ray and the corners taken as the float32 values they are, a point
    on an edge or corner a hit, both sides alike, a ray in the triangle's plane a miss. It rules
    on the rays where float32 engines part ways: a ray that passes within a fraction of a float32
    ulp of a triangle's edge may be hit by one engine and not by another, and `claimed` accepts
    both (its 16-ulp tolerance)."""
    O = [Fraction(float(x)) for x in o]
    D = [Fraction(float(x)) for x in d]
    P = [[Fraction(float(x)) for x in V[T[prim][k]]] for k in range(3)]

    def sub(a, b):
        return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]

    def cross(a, b):
        return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]

    def dot(a, b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    rel = [sub(p, O) for p in P]
    # The signed volume of each edge with the ray: the ray passes inside where all agree in sign.
    vol = [dot(cross(rel[k], rel[(k + 1) % 3]), D) for k in range(3)]
    if not (all(v >= 0 for v in vol) or all(v <= 0 for v in vol)) or all(v == 0 for v in vol):
        return None
    n = cross(sub(P[1], P[0]), sub(P[2], P[0]))
    den = dot(n, D)
    if den == 0:
        return None
    t = dot(n, rel[0]) / den
    if t < Fraction(float(tmin)) or (tmax != float("inf") and t > Fraction(float(tmax))):
        return None
    return t


def nearest_hit(V, T, rays, prims):
    """Per ray, the nearest hit (float64 t, inf where none) that the engines' answers show is
    there: the closest of their claims that `claimed` verifies, and where the engines do not all
    agree within 1e-4 of t, the closest claim that exact arithmetic confirms (exact_hit_t). An
    engine's answer beyond it passed through a surface (measure's leak); an engine's claimed hit
    on a triangle that the exact ray misses no longer makes the others' right answers leaks."""
    ts = []
    for prim in prims:
        t64, valid = claimed(V, T, rays, prim)
        ts.append(np.where((prim >= 0) & valid, t64, np.inf))
    ts = np.array(ts)
    nearest, farthest = ts.min(0), ts.max(0)
    for i in np.nonzero(np.isfinite(nearest) & ~(farthest <= nearest + 1e-4 * np.abs(nearest)))[0]:
        confirmed = [exact_hit_t(V, T, rays.O[i], rays.D[i], p, rays.tmin, rays.tmax)
                     for p in {int(prim[i]) for prim in prims if prim[i] >= 0}]
        nearest[i] = min((float(t) for t in confirmed if t is not None), default=np.inf)
    return nearest


def relative_t_error(t_engine, t_ref):
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.abs(t_engine.astype(np.float64) - t_ref) / np.maximum(np.abs(t_ref), 1e-30)
    return e[np.isfinite(e)]


def measure(V, T, rays, result, verdict, nearest_t=None):
    """Error of one engine's result on one ray set.

    verdict: the brute-force oracle on a sample (or None); nearest_t: for closest-hit sets, the
    nearest hit the engines show is there on every ray (nearest_hit: float64, inf where none),
    which catches an engine that passes through a surface another engine found.
    A leak is a miss or a hit beyond a surface the ray surely meets. A hit nearer than the
    oracle's nearest is not one: where `claimed` rejects its triangle it is a false hit, else a
    graze within float32 rounding of the triangle's edge.
    """
    m = dict(oracle_rays=0, ambiguous=0, disagree=0, false_hits=0, leaks=0, t_err_p99=np.nan, t_err_max=np.nan)
    hit = np.asarray(result.hit, bool)
    if rays.query == "intersect":
        t64, valid = claimed(V, T, rays, result.prim)
        m["false_hits"] += int(np.count_nonzero(~valid))
        err = relative_t_error(result.t[hit & valid], t64[hit & valid])
        if len(err):
            m["t_err_p99"], m["t_err_max"] = float(np.quantile(err, 0.99)), float(err.max())
        if nearest_t is not None:
            mine = np.where(hit & valid, t64, np.inf)
            fin = np.isfinite(nearest_t)
            closer = np.zeros(len(mine), bool)
            closer[fin] = nearest_t[fin] < mine[fin] - 1e-4 * np.abs(nearest_t[fin])
            m["leaks"] += int(np.count_nonzero(closer))
    if verdict is not None:
        h = hit[verdict.idx]
        sure = ~verdict.ambiguous
        m["oracle_rays"] = len(verdict.idx)
        m["ambiguous"] = int(np.count_nonzero(verdict.ambiguous))
        m["disagree"] = int(np.count_nonzero(sure & (h != verdict.hit)))
        m["false_hits"] += int(np.count_nonzero(h & verdict.miss)) if rays.query == "occluded" else 0
        if rays.query == "occluded" or nearest_t is None:
            m["leaks"] += int(np.count_nonzero(~h & verdict.hit))
        if rays.query == "intersect" and len(verdict.idx):
            te = result.t[verdict.idx].astype(np.float64)
            same = h & verdict.hit & ((verdict.flag & NEAREST_UNSURE) == 0)
            err = relative_t_error(te[same], verdict.t[same])
            near = err < 1e-3
            if nearest_t is None:  # beyond the oracle's certain nearest hit: through that surface
                m["leaks"] += int(np.count_nonzero(~near & (te[same] > verdict.t[same])))
            if len(err[near]):
                m["t_err_oracle_max"] = float(err[near].max())
    return m
