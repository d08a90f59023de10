# SPDX-License-Identifier: GPL-3.0-or-later
"""Rays aimed exactly at the vertices and edge midpoints of closed meshes: each one must hit
(a miss is a leak through the mesh)."""
import numpy as np

import nk_scenes

F32 = np.float32


def edges(T):
    e = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    return np.unique(np.sort(e, axis=1), axis=0)


def targets(V, T):
    """Every vertex and every edge midpoint (float32 midpoints, on or a rounding off the edge)."""
    e = edges(T)
    mid = ((V[e[:, 0]].astype(np.float64) + V[e[:, 1]]) / 2).astype(F32)
    return np.concatenate([V, mid])


def closed_meshes():
    """name -> (V, T, inside(P) -> a point strictly inside the mesh near each target P)."""
    def sphere_inside(P):
        return np.zeros_like(P)

    def torus_inside(P, R=1.0):
        u = np.arctan2(P[:, 1], P[:, 0])
        return np.column_stack([R * np.cos(u), R * np.sin(u), np.zeros(len(P))])

    def boxes_inside(boxes):
        def inside(P):
            out = np.empty_like(P, dtype=np.float64)
            for lo, hi in boxes:  # centre of the box the target lies on
                on = np.all((P >= lo) & (P <= hi), axis=1)
                out[on] = (lo.astype(np.float64) + hi) / 2
            return out
        return inside

    V, T = nk_scenes.uv_sphere(24, 48)
    yield "sphere", V, T, sphere_inside
    V, T = nk_scenes.torus(48, 24)
    yield "torus", V, T, torus_inside
    boxes = nk_scenes.box_city_boxes(4, seed=5)
    V, T = nk_scenes.boxes_mesh(boxes)
    yield "boxes", V, T, boxes_inside(boxes)


NUDGE = np.array([0.0123, -0.0217, 0.0311])


def leak_rays(V, T, inside, offset, seed=0, on_planes=False):
    """Rays from inside (at each target) and from outside (through each target into the
    mesh), for the mesh moved by `offset`. Inside origins are the meshes' centres, which lie
    on their symmetry (and split) planes, when on_planes; else nudged off them.
    Returns (V, O, D, n_inside)."""
    rng = np.random.default_rng(seed)
    P = targets(V, T).astype(np.float64)
    C = inside(P)
    if not on_planes:
        C = C + NUDGE * 0.3
    out = P - C  # outward, roughly along the normal
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    tilt = rng.normal(size=P.shape) * 0.25
    start_out = P + 2.0 * (out + tilt - out * np.sum(tilt * out, 1, keepdims=True))
    off = np.asarray(offset, np.float64)
    Vs = (V + off).astype(F32)
    Ps = (P + off).astype(F32)  # targets are re-rounded at the offset: they stay vertices
    Ps_v = (V + off).astype(F32)
    Ps[:len(V)] = Ps_v          # vertices exactly equal to the moved mesh's vertices
    e = edges(T)
    Ps[len(V):] = ((Vs[e[:, 0]].astype(np.float64) + Vs[e[:, 1]]) / 2).astype(F32)
    O_in = (C + off).astype(F32)
    O_out = (start_out + off).astype(F32)
    O = np.concatenate([O_in, O_out])
    D = np.concatenate([Ps - O_in, Ps - O_out]).astype(F32)
    return Vs, O, D, len(O_in)
