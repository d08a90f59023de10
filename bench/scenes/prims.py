# SPDX-License-Identifier: GPL-3.0-or-later
"""Tessellated primitives, vectorised over many instances (spheres, cones, boxes, quads).

Every function returns (V float64 (n,3), T int64 (m,3)); MeshBuilder concatenates them.
Instances share one template so a million triangles take well under a second.
"""
import numpy as np


class MeshBuilder:
    def __init__(self):
        self.parts = []

    def add(self, V, T):
        self.parts.append((np.asarray(V, np.float64).reshape(-1, 3), np.asarray(T, np.int64).reshape(-1, 3)))
        return self

    def build(self):
        Vs, Ts, base = [], [], 0
        for V, T in self.parts:
            Vs.append(V)
            Ts.append(T + base)
            base += len(V)
        if not Vs:
            return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32)
        return np.concatenate(Vs).astype(np.float32), np.concatenate(Ts).astype(np.int32)


def _instances(V0, T0, transform):
    """transform(V0) -> (k, n, 3) instance vertices; triangles are offset per instance."""
    V = transform(V0)
    k, n = V.shape[0], V0.shape[0]
    T = T0[None, :, :] + (np.arange(k) * n)[:, None, None]
    return V.reshape(-1, 3), T.reshape(-1, 3)


def sphere_template(n_lon):
    """UV sphere with poles; n_lat = n_lon // 2 rings; 2*n_lon*(n_lat-1) triangles."""
    n_lat = max(2, n_lon // 2)
    theta = np.linspace(0, np.pi, n_lat + 1)[1:-1]
    phi = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack([st * np.cos(phi), st * np.sin(phi), np.broadcast_to(ct, (len(theta), n_lon))], -1)
    V = np.concatenate([[[0, 0, 1]], ring.reshape(-1, 3), [[0, 0, -1]]])
    tris = []
    j = np.arange(n_lon)
    jn = (j + 1) % n_lon
    tris.append(np.stack([np.zeros(n_lon, int), 1 + j, 1 + jn], -1))
    for r in range(len(theta) - 1):
        a, b = 1 + r * n_lon, 1 + (r + 1) * n_lon
        tris.append(np.stack([a + j, b + j, b + jn], -1))
        tris.append(np.stack([a + j, b + jn, a + jn], -1))
    last = len(V) - 1
    a = 1 + (len(theta) - 1) * n_lon
    tris.append(np.stack([a + j, np.full(n_lon, last), a + jn], -1))
    return V, np.concatenate(tris)


def spheres(centers, radii, n_lon):
    centers = np.asarray(centers, np.float64).reshape(-1, 3)
    radii = np.broadcast_to(np.asarray(radii, np.float64), (len(centers),))
    V0, T0 = sphere_template(n_lon)
    return _instances(V0, T0, lambda V: centers[:, None, :] + radii[:, None, None] * V[None])


def sphere_triangles(n_lon):
    n_lat = max(2, n_lon // 2)
    return 2 * n_lon * (n_lat - 1)


def _frames(axes):
    """Orthonormal (u, w) perpendicular to each axis."""
    a = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    helper = np.where(np.abs(a[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    u = np.cross(a, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return a, u, np.cross(a, u)


def cones(p0, p1, r0, r1, n_side, caps=True):
    """Truncated cones (cylinders when r0 == r1) from p0 to p1, closed with caps."""
    p0 = np.asarray(p0, np.float64).reshape(-1, 3)
    p1 = np.asarray(p1, np.float64).reshape(-1, 3)
    k = len(p0)
    r0 = np.broadcast_to(np.asarray(r0, np.float64), (k,))
    r1 = np.broadcast_to(np.asarray(r1, np.float64), (k,))
    a, u, w = _frames(p1 - p0)
    phi = np.linspace(0, 2 * np.pi, n_side, endpoint=False)
    c, s = np.cos(phi), np.sin(phi)
    radial = c[None, :, None] * u[:, None, :] + s[None, :, None] * w[:, None, :]  # (k, n, 3)
    bottom = p0[:, None, :] + r0[:, None, None] * radial
    top = p1[:, None, :] + r1[:, None, None] * radial
    V = np.concatenate([bottom, top, p0[:, None, :], p1[:, None, :]], axis=1)  # (k, 2n+2, 3)
    j = np.arange(n_side)
    jn = (j + 1) % n_side
    T0 = [np.stack([j, jn, n_side + jn], -1), np.stack([j, n_side + jn, n_side + j], -1)]
    if caps:
        T0 += [np.stack([np.full(n_side, 2 * n_side), jn, j], -1),
               np.stack([np.full(n_side, 2 * n_side + 1), n_side + j, n_side + jn], -1)]
    T0 = np.concatenate(T0)
    n = V.shape[1]
    T = T0[None] + (np.arange(k) * n)[:, None, None]
    return V.reshape(-1, 3), T.reshape(-1, 3)


_BOX_V = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], np.float64)
_BOX_T = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6],   # z- z+
                   [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7],   # y- y+
                   [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])  # x- x+


def boxes(lo, hi):
    """Axis-aligned closed boxes, 12 triangles each."""
    lo = np.asarray(lo, np.float64).reshape(-1, 3)
    hi = np.asarray(hi, np.float64).reshape(-1, 3)
    return _instances(_BOX_V, _BOX_T, lambda V: lo[:, None, :] + (hi - lo)[:, None, :] * V[None])


def grid_quad(origin, du, dv, nu, nv):
    """A planar rectangle origin + s*du + t*dv split into nu x nv cells (2 triangles each)."""
    s = np.linspace(0, 1, nu + 1)
    t = np.linspace(0, 1, nv + 1)
    S, Tt = np.meshgrid(s, t, indexing="ij")
    V = np.asarray(origin, np.float64) + S[..., None] * np.asarray(du, np.float64) + Tt[..., None] * np.asarray(dv, np.float64)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = (i * (nv + 1) + j).ravel()
    b, c, d = a + (nv + 1), a + 1, a + nv + 2
    T = np.concatenate([np.stack([a, b, d], -1), np.stack([a, d, c], -1)])
    return V.reshape(-1, 3), T


def ground(center, half, z, n=1):
    """Square floor at height z."""
    cx, cy = center
    return grid_quad([cx - half, cy - half, z], [2 * half, 0, 0], [0, 2 * half, 0], n, n)
