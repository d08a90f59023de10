# SPDX-License-Identifier: GPL-3.0-or-later
"""Reference answers: a float64 brute-force ray/triangle oracle, an exact oracle for
axis-aligned boxes, and a thin embreex wrapper."""
from fractions import Fraction

import numpy as np

EDGE_EPS = 1e-7   # relative barycentric margin: closer to an edge than this is "ambiguous"


def brute_force(V, T, O, D, tmin=0.0, tmax=np.inf, chunk_pairs=2_000_000):
    """Closest hit of every ray against every triangle, Moeller-Trumbore in float64.

    Returns (t, prim, ambiguous): t = inf and prim = -1 on a miss; ambiguous marks rays
    whose answer could flip within EDGE_EPS of an edge, near-parallel triangles or t near
    the bounds (float32 engines may decide those either way)."""
    V = np.asarray(V, np.float64)
    T = np.asarray(T, np.int64)
    O = np.asarray(O, np.float64)
    D = np.asarray(D, np.float64)
    n = len(O)
    lo = np.broadcast_to(np.asarray(tmin, np.float64), (n,))
    hi = np.broadcast_to(np.asarray(tmax, np.float64), (n,))
    t_out = np.full(n, np.inf)
    p_out = np.full(n, -1, np.int64)
    amb = np.zeros(n, bool)
    if len(T) == 0:
        return t_out, p_out, amb
    v0, v1, v2 = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    e1, e2 = v1 - v0, v2 - v0
    scale = np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
    step = max(1, chunk_pairs // len(T))
    with np.errstate(divide="ignore", invalid="ignore"):
        for a in range(0, n, step):
            o, d = O[a:a + step, None, :], D[a:a + step, None, :]
            p = np.cross(d, e2)
            det = np.einsum("rmk,mk->rm", p, e1)
            s = o - v0
            u = np.einsum("rmk,rmk->rm", s, p) / det
            q = np.cross(s, e1)
            v = np.einsum("rmk,rmk->rm", d, q) / det
            t = np.einsum("mk,rmk->rm", e2, q) / det
            w = 1 - u - v
            dn = np.linalg.norm(D[a:a + step], axis=1)[:, None]
            flat = np.abs(det) <= 1e-9 * scale * dn
            lo_c, hi_c = lo[a:a + step, None], hi[a:a + step, None]
            tol = 1e-6 * np.maximum(np.abs(t), 1e-30)
            strict = (u > EDGE_EPS) & (v > EDGE_EPS) & (w > EDGE_EPS) & ~flat
            in_bounds = (t >= lo_c + tol) & (t <= hi_c - tol)
            near_bounds = (t >= lo_c - tol) & (t <= hi_c + tol)
            definite = strict & in_bounds
            maybe = ((u > -EDGE_EPS) & (v > -EDGE_EPS) & (w > -EDGE_EPS) & near_bounds & ~definite) | (
                flat & (np.abs(u) < 2) & (np.abs(v) < 2))
            td = np.where(definite, t, np.inf)
            k = np.argmin(td, axis=1)
            best = td[np.arange(len(k)), k]
            t_out[a:a + step] = best
            p_out[a:a + step] = np.where(np.isfinite(best), k, -1)
            tm = np.where(maybe, np.where(np.isfinite(t), t, -np.inf), np.inf).min(axis=1)
            amb[a:a + step] = (tm < np.inf) & (tm <= best + 1e-6 * np.abs(best) + 1e-30)
    return t_out, p_out, amb


def t_of(V, T, O, D, prim):
    """float64 distance along each ray to the plane of triangle prim (inf where prim < 0)."""
    V = np.asarray(V, np.float64)
    O = np.asarray(O, np.float64)
    D = np.asarray(D, np.float64)
    prim = np.asarray(prim)
    out = np.full(len(O), np.inf)
    ok = prim >= 0
    tri = np.asarray(T)[prim[ok]]
    v0, v1, v2 = V[tri[:, 0]], V[tri[:, 1]], V[tri[:, 2]]
    n = np.cross(v1 - v0, v2 - v0)
    with np.errstate(divide="ignore", invalid="ignore"):
        out[ok] = np.einsum("ij,ij->i", v0 - O[ok], n) / np.einsum("ij,ij->i", D[ok], n)
    return out


def _exact_meets(o, d, tmin, tmax, lo, hi):
    """Exact rational test: does the segment o + t d, t in [tmin, tmax], meet the closed box?"""
    a, b = Fraction(float(tmin)), (None if np.isinf(tmax) else Fraction(float(tmax)))
    for k in range(3):
        ok, dk, lk, hk = Fraction(float(o[k])), Fraction(float(d[k])), Fraction(float(lo[k])), Fraction(float(hi[k]))
        if dk == 0:
            if ok < lk or ok > hk:
                return False
            continue
        t0, t1 = (lk - ok) / dk, (hk - ok) / dk
        if t0 > t1:
            t0, t1 = t1, t0
        a = max(a, t0)
        b = t1 if b is None else min(b, t1)
        if a > b:
            return False
    return True


def segment_meets_boxes(O, D, tmin, tmax, boxes, margin=1e-9):
    """For each ray: does its segment [tmin, tmax] meet any closed box (k,2,3)? Exact: float64
    with a margin decides the clear cases, exact rationals the rest. Returns (meets, rational
    count)."""
    O = np.asarray(O, np.float64)
    D = np.asarray(D, np.float64)
    n = len(O)
    tmin = np.broadcast_to(np.asarray(tmin, np.float64), (n,))
    tmax = np.broadcast_to(np.asarray(tmax, np.float64), (n,))
    meets = np.zeros(n, bool)
    unsure_pairs = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for bi, (lo, hi) in enumerate(np.asarray(boxes, np.float64)):
            a, b = tmin.copy(), tmax.copy()
            inside = np.ones(n, bool)
            for k in range(3):
                zero = D[:, k] == 0
                inside &= ~zero | ((O[:, k] >= lo[k]) & (O[:, k] <= hi[k]))
                t0 = (lo[k] - O[:, k]) / D[:, k]
                t1 = (hi[k] - O[:, k]) / D[:, k]
                near, far = np.minimum(t0, t1), np.maximum(t0, t1)
                a = np.where(zero, a, np.maximum(a, near))
                b = np.where(zero, b, np.minimum(b, far))
            gap = b - a
            size = np.abs(a) + np.abs(np.where(np.isfinite(b), b, 0)) + 1e-300
            clear_yes = inside & (gap > margin * size)
            unsure = inside & ~clear_yes & (gap >= -margin * size)
            meets |= clear_yes
            unsure_pairs += [(i, bi) for i in np.nonzero(unsure & ~meets)[0]]
    boxes = np.asarray(boxes)
    for i, bi in unsure_pairs:
        if not meets[i] and _exact_meets(O[i], D[i], tmin[i], tmax[i], boxes[bi][0], boxes[bi][1]):
            meets[i] = True
    return meets, len(unsure_pairs)


def check_against_oracle(V, T, O, D, hits, tmin=0.0, tmax=np.inf, t_rel=1e-5):
    t64, p64, ambiguous = brute_force(V, T, O, D, tmin, tmax)
    hit = hits.prim >= 0
    wrong = (hit != np.isfinite(t64)) & ~ambiguous
    assert not wrong.any(), f"{wrong.sum()} wrong hit/miss answers, first rays {np.nonzero(wrong)[0][:5].tolist()}"
    both = hit & np.isfinite(t64) & ~ambiguous
    tol = t_rel * float(np.linalg.norm(np.ptp(np.asarray(V, np.float64), axis=0))) / np.linalg.norm(D[both].astype(np.float64), axis=1)
    dt = np.abs(hits.t[both] - t64[both])
    assert np.all(dt <= tol), f"max |t - t64| = {dt.max()}"
    diff = np.nonzero(both & (hits.prim != p64) & ~ambiguous)[0]
    if len(diff):
        t_ours = t_of(V, T, O[diff], D[diff], hits.prim[diff])
        assert np.allclose(t_ours, t64[diff], rtol=1e-5, atol=0), "prim differs from the oracle away from a tie"
    return int(ambiguous.sum())


def assert_same_answers(V, T, a, b, ray_sets, occluded_tmax=1.5):
    """Two trees over V, T (built with different options) answer alike: the same hits and t,
    the same occlusion, and another triangle only where two meet at exactly the same t (an
    edge or corner), on at most one ray in a thousand."""
    for origins, directions in ray_sets:
        ha, hb = a.intersect(origins, directions), b.intersect(origins, directions)
        assert np.array_equal(ha.hit, hb.hit)
        assert np.array_equal(ha.t, hb.t)
        differ = np.nonzero(ha.prim != hb.prim)[0]
        assert len(differ) <= len(origins) // 1000
        if len(differ):
            ta = t_of(V, T, origins[differ], directions[differ], ha.prim[differ])
            tb = t_of(V, T, origins[differ], directions[differ], hb.prim[differ])
            assert np.allclose(ta, tb, rtol=1e-6, atol=0)
        assert np.array_equal(a.occluded(origins, directions, tmax=occluded_tmax),
                              b.occluded(origins, directions, tmax=occluded_tmax))


def embree_scene(V, T):
    import embreex.mesh_construction as mc
    import embreex.rtcore_scene as rs
    scene = rs.EmbreeScene()
    mc.TriangleMesh(scene, np.ascontiguousarray(V, np.float32), np.ascontiguousarray(T, np.int32))
    return scene


def embree_intersect(scene, O, D):
    """-> (t, prim, u, v) from embreex (t = inf on a miss)."""
    r = scene.run(np.ascontiguousarray(O, np.float32), np.ascontiguousarray(D, np.float32), output=1)
    prim = np.asarray(r["primID"]).astype(np.int64)
    t = np.where(prim >= 0, np.asarray(r["tfar"], np.float64), np.inf)
    return t, prim, np.asarray(r["u"]), np.asarray(r["v"])


def embree_occluded(scene, O, D, tmax):
    """Embree's any-hit over (0, tmax] (its tnear is fixed at 0)."""
    dists = np.ascontiguousarray(np.broadcast_to(np.asarray(tmax, np.float32), (len(O),)))
    r = scene.run(np.ascontiguousarray(O, np.float32), np.ascontiguousarray(D, np.float32), dists=dists.copy(),
                  query="OCCLUDED")
    return np.asarray(r) == 0


def first_box_entry(O, D, tmin, tmax, boxes):
    """float64 t where each segment first enters a box (inf if none); valid for segments
    starting outside every box."""
    O = np.asarray(O, np.float64)
    D = np.asarray(D, np.float64)
    n = len(O)
    best = np.full(n, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for lo, hi in np.asarray(boxes, np.float64):
            a = np.full(n, float(tmin))
            b = np.broadcast_to(np.asarray(tmax, np.float64), (n,)).copy()
            for k in range(3):
                zero = D[:, k] == 0
                t0, t1 = (lo[k] - O[:, k]) / D[:, k], (hi[k] - O[:, k]) / D[:, k]
                a = np.where(zero, a, np.maximum(a, np.minimum(t0, t1)))
                b = np.where(zero, np.where((O[:, k] >= lo[k]) & (O[:, k] <= hi[k]), b, -np.inf),
                             np.minimum(b, np.maximum(t0, t1)))
            best = np.where(a <= b, np.minimum(best, a), best)
    return best
