# SPDX-License-Identifier: GPL-3.0-or-later
"""Haines' Standard Procedural Databases (1987), as used in Havran's thesis, tessellated.

The generators follow the spirit of the SPD programs (same objects, same recursion) rather than
their exact numbers; each takes a detail parameter and has a triangle-count formula so that a
size can be picked without building. Each returns (V, T, view) with view a dict of camera and
lights.
"""
import os

import numpy as np

from .prims import MeshBuilder, cones, ground, grid_quad, sphere_triangles, spheres

HERE = os.path.dirname(os.path.abspath(__file__))


def _view(eye, target, fov, point, area_center, area_u, area_v, up=(0, 0, 1)):
    return dict(eye=np.array(eye, float), target=np.array(target, float), up=np.array(up, float), fov=fov,
                point_light=np.array(point, float), area_center=np.array(area_center, float),
                area_u=np.array(area_u, float), area_v=np.array(area_v, float))


# --- balls: the sphereflake -------------------------------------------------------------------
def _flake_dirs():
    """Nine child directions in a frame whose +z is the parent's axis: six around, three above."""
    d = []
    for k in range(6):
        a = np.radians(60 * k)
        d.append((np.cos(a), np.sin(a), 0.0))
    for k in range(3):
        a = np.radians(30 + 120 * k)
        e = np.radians(60)
        d.append((np.cos(a) * np.cos(e), np.sin(a) * np.cos(e), np.sin(e)))
    return np.array(d)


def _frame(axis):
    a = axis / np.linalg.norm(axis)
    h = np.array([1.0, 0, 0]) if abs(a[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(a, h)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(a, u), a], 1)  # columns u, w, a


def balls(level, n_lon):
    centers, radii = [np.zeros(3)], [1.0]
    frontier = [(np.zeros(3), 1.0, np.array([0, 0, 1.0]))]
    dirs = _flake_dirs()
    for _ in range(level):
        nxt = []
        for c, r, axis in frontier:
            for d in dirs @ _frame(axis).T:
                cc, rr = c + d * (r + r / 3), r / 3
                centers.append(cc)
                radii.append(rr)
                nxt.append((cc, rr, d))
        frontier = nxt
    mb = MeshBuilder().add(*spheres(np.array(centers), np.array(radii), n_lon)).add(*ground((0, 0), 6, -1.0))
    view = _view((2.1, 1.3, 1.7), (0, 0, 0), 45, (4, 3, 2), (-3, 1, 5), (1, 0, 0), (0, 1, 0))
    return (*mb.build(), view)


def balls_count(level, n_lon):
    return (9 ** (level + 1) - 1) // 8 * sphere_triangles(n_lon) + 2


# --- gears ------------------------------------------------------------------------------------
def _gear(center, radius, teeth, sub, thickness, phase):
    """One toothed gear: extruded profile with a round hole, 8 * P triangles for P profile points."""
    pieces = 4 * sub
    P = teeth * pieces
    ang = phase + np.arange(P) * 2 * np.pi / P
    k = (np.arange(P) % pieces) / pieces   # position within one tooth
    tip = (k >= 0.25) & (k < 0.75)
    rad = np.where(tip, radius * 1.08, radius * 0.92)
    prof = np.stack([rad * np.cos(ang), rad * np.sin(ang)], -1)
    hole = np.stack([0.25 * radius * np.cos(ang), 0.25 * radius * np.sin(ang)], -1)
    z0, z1 = center[2], center[2] + thickness
    rings = [np.c_[prof, np.full(P, z0)], np.c_[prof, np.full(P, z1)], np.c_[hole, np.full(P, z0)],
             np.c_[hole, np.full(P, z1)]]
    V = np.concatenate(rings) + np.array([center[0], center[1], 0])
    j = np.arange(P)
    jn = (j + 1) % P
    O0, O1, H0, H1 = 0, P, 2 * P, 3 * P

    def strip(a, b):
        return [np.stack([a + j, a + jn, b + jn], -1), np.stack([a + j, b + jn, b + j], -1)]

    T = np.concatenate(strip(O0, O1) + strip(O1, H1) + strip(H1, H0) + strip(H0, O0))
    return V, T


def gears(grid, sub, teeth=20):
    mb = MeshBuilder()
    pitch = 2.0
    for i in range(grid):
        for j in range(grid):
            phase = (np.pi / teeth) * ((i + j) % 2)
            z = 0.3 * ((i * 7 + j * 3) % 4)
            mb.add(*_gear((i * pitch, j * pitch, z), 1.0, teeth, sub, 0.4, phase))
    span = (grid - 1) * pitch
    mb.add(*ground((span / 2, span / 2), span / 2 + 3, -0.5))
    c = span / 2
    view = _view((c - 0.9 * span - 3, c - 0.6 * span - 3, 0.8 * span + 4), (c, c, 0), 45,
                 (c + span, c - span / 2, span + 5), (c, c, span + 6), (2, 0, 0), (0, 2, 0))
    return (*mb.build(), view)


def gears_count(grid, sub, teeth=20):
    return grid * grid * 8 * teeth * 4 * sub + 2


# --- mount: a fractal mountain with four spheres -----------------------------------------------
def _mountain(L, seed=7, size=10.0, roughness=0.55):
    """Midpoint displacement on a triangular lattice of 2^L segments per side (4^L triangles).
    Heights depend only on the lattice point, so shared edges never crack."""
    N = 2 ** L
    rng = np.random.default_rng(seed)
    H = np.zeros((N + 1, N + 1))
    s, amp = N, size * 0.35
    while s > 1:
        h = s // 2
        idx = np.arange(0, N + 1, h)
        I, J = np.meshgrid(idx, idx, indexing="ij")
        inside = I + J <= N
        new = inside & ((I % s != 0) | (J % s != 0))
        I, J = I[new], J[new]
        ai, aj = I % s == h, J % s == h
        # endpoints of the edge whose midpoint is (I, J)
        di = np.where(ai & ~aj, h, np.where(ai & aj, h, 0))
        dj = np.where(~ai & aj, h, np.where(ai & aj, -h, 0))
        H[I, J] = 0.5 * (H[I - di, J - dj] + H[I + di, J + dj]) + amp * rng.standard_normal(len(I))
        s, amp = h, amp * roughness
    i, j = np.meshgrid(np.arange(N + 1), np.arange(N + 1), indexing="ij")
    keep = i + j <= N
    index = -np.ones((N + 1, N + 1), np.int64)
    index[keep] = np.arange(keep.sum())
    # lattice (i, j) -> plane: corners (0,0), (size,0), (size/2, size*sqrt(3)/2)
    x = (i + 0.5 * j) / N * size
    y = j * (np.sqrt(3) / 2) / N * size
    edge = np.minimum.reduce([i, j, N - i - j]) / N  # fade to 0 at the border
    z = np.maximum(H, -0.5) * np.clip(edge * 6, 0, 1)
    V = np.stack([x[keep], y[keep], z[keep]], -1)
    I, J = np.meshgrid(np.arange(N), np.arange(N), indexing="ij")
    up = I + J + 1 <= N
    down = I + J + 2 <= N
    T = np.concatenate([
        np.stack([index[I[up], J[up]], index[I[up] + 1, J[up]], index[I[up], J[up] + 1]], -1),
        np.stack([index[I[down] + 1, J[down]], index[I[down] + 1, J[down] + 1], index[I[down], J[down] + 1]], -1)])
    return V, T


def mount(L, n_lon=32):
    size = 10.0
    mb = MeshBuilder().add(*_mountain(L, size=size))
    c = np.array([size / 2, size * np.sqrt(3) / 6, 0])
    centers = c + np.array([[-1.5, -0.8, 3.5], [1.5, -0.6, 3.8], [0.2, 1.5, 4.2], [0.0, -0.2, 5.4]])
    mb.add(*spheres(centers, [0.6, 0.5, 0.7, 0.45], n_lon))
    view = _view(c + (-2, -11, 7), c + (0, 0, 2), 50, c + (-6, -8, 14), c + (0, 0, 15), (3, 0, 0), (0, 3, 0))
    return (*mb.build(), view)


def mount_count(L, n_lon=32):
    return 4 ** L + 4 * sphere_triangles(n_lon)


# --- rings: pentagonal rings of cylinders joined by spheres -----------------------------------
def rings(m, n):
    rng = np.random.default_rng(3)
    p0s, p1s, centers = [], [], []
    R, spacing = 1.0, 2.6
    ang = np.radians(72 * np.arange(6))
    for i in range(m):
        for j in range(m):
            for k in range(m):
                c = np.array([i, j, k], float) * spacing
                # each ring lies in a random plane, like links of a loose chain
                q = rng.standard_normal(3)
                fr = np.linalg.qr(np.c_[q, rng.standard_normal((3, 2))])[0]
                pts = c + R * (np.cos(ang)[:, None] * fr[:, 0] + np.sin(ang)[:, None] * fr[:, 1])
                p0s.append(pts[:5])
                p1s.append(pts[1:])
                centers.append(pts[:5])
    p0s, p1s, centers = np.concatenate(p0s), np.concatenate(p1s), np.concatenate(centers)
    mb = MeshBuilder().add(*cones(p0s, p1s, 0.15, 0.15, n, caps=False)).add(*spheres(centers, 0.15, n))
    span = (m - 1) * spacing
    mb.add(*ground((span / 2, span / 2), span + 4, -2.0))
    c = span / 2
    view = _view((c - span - 4, c - 1.3 * span - 5, c + 0.8 * span + 3), (c, c, c), 45,
                 (c + span, c - span, 2 * span + 6), (c, c, 2 * span + 8), (2, 0, 0), (0, 2, 0))
    return (*mb.build(), view)


def rings_count(m, n):
    return m ** 3 * 5 * (2 * n + sphere_triangles(n)) + 2


# --- teapot: Newell's Bezier patches ---------------------------------------------------------
def _teapot_patches():
    rows = [line.split() for line in open(os.path.join(HERE, "teapot_patches.txt")) if not line.startswith("#")]
    patches = np.array([[int(x) for x in r] for r in rows[:32]])
    points = np.array([[float(x) for x in r] for r in rows[32:]])
    return points[patches]  # (32, 16, 3)


def _bernstein(t):
    t = np.asarray(t)
    s = 1 - t
    return np.stack([s ** 3, 3 * t * s ** 2, 3 * t ** 2 * s, t ** 3], -1)


def teapot_mesh(n, transform=None):
    """Each patch sampled on an (n+1) x (n+1) grid: 2 n^2 triangles per patch, 64 n^2 in all.
    The degenerate rows at the lid and bottom give zero-area triangles, as the real data does."""
    cp = _teapot_patches().reshape(32, 4, 4, 3)
    B = _bernstein(np.linspace(0, 1, n + 1))
    P = np.einsum("ui,vj,pijc->puvc", B, B, cp).reshape(32, -1, 3)
    if transform is not None:
        P = transform(P)
    _, T0 = grid_quad([0, 0, 0], [1, 0, 0], [0, 1, 0], n, n)
    T = T0[None] + (np.arange(32) * (n + 1) ** 2)[:, None, None]
    return P.reshape(-1, 3), T.reshape(-1, 3)


def teapot(n):
    mb = MeshBuilder().add(*teapot_mesh(n)).add(*ground((0, 0), 8, 0.0))
    view = _view((-6, -8, 5), (0, 0, 1.3), 40, (-4, -5, 8), (3, -2, 9), (2, 0, 0), (0, 2, 0))
    return (*mb.build(), view)


def teapot_count(n):
    return 64 * n * n + 2


# --- tetra: Sierpinski tetrahedron ------------------------------------------------------------
def tetra(L):
    base = np.array([[1, 1, 1], [-1, -1, 1], [-1, 1, -1], [1, -1, -1]], float)
    offsets = np.zeros((1, 3))
    scale = 1.0
    for _ in range(L):
        scale /= 2
        offsets = (offsets[:, None, :] + base[None, :, :] * scale).reshape(-1, 3)
    V = offsets[:, None, :] + base[None] * scale
    T0 = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    T = T0[None] + (np.arange(len(offsets)) * 4)[:, None, None]
    mb = MeshBuilder().add(V.reshape(-1, 3), T.reshape(-1, 3))
    view = _view((1.6, -2.9, 1.9), (0, 0, 0), 45, (3, -4, 5), (-2, -1, 6), (1, 0, 0), (0, 1, 0))
    return (*mb.build(), view)


def tetra_count(L):
    return 4 ** (L + 1)


# --- tree: branching cones with spherical leaves ---------------------------------------------
def tree(depth, n_side=8, n_leaf=8):
    rng = np.random.default_rng(11)
    p0s, p1s, r0s, r1s, leaves, leaf_r = [], [], [], [], [], []
    stack = [(np.zeros(3), np.array([0, 0, 1.0]), 1.6, 0.12, 0)]
    while stack:
        p, d, length, r, level = stack.pop()
        q = p + d * length
        p0s.append(p)
        p1s.append(q)
        r0s.append(r)
        r1s.append(r * 0.7)
        if level == depth:
            leaves.append(q)
            leaf_r.append(max(0.04, length * 0.35))
            continue
        base = _frame(d)
        spin = rng.uniform(0, 2 * np.pi)
        for k in range(2):
            a = spin + np.pi * k
            e = np.radians(rng.uniform(25, 45))
            nd = base @ np.array([np.cos(a) * np.sin(e), np.sin(a) * np.sin(e), np.cos(e)])
            stack.append((q, nd / np.linalg.norm(nd), length * 0.78, r * 0.7, level + 1))
    mb = MeshBuilder().add(*cones(np.array(p0s), np.array(p1s), np.array(r0s), np.array(r1s), n_side))
    mb.add(*spheres(np.array(leaves), np.array(leaf_r), n_leaf))
    mb.add(*ground((0, 0), 8, 0.0))
    view = _view((5.5, -6.5, 4.0), (0, 0, 3.0), 50, (6, -4, 12), (-3, 2, 14), (3, 0, 0), (0, 3, 0))
    return (*mb.build(), view)


def tree_count(depth, n_side=8, n_leaf=8):
    return (2 ** (depth + 1) - 1) * 4 * n_side + 2 ** depth * sphere_triangles(n_leaf) + 2


# name -> (generator, count formula, candidate parameter tuples)
SPD = {
    "balls": (balls, balls_count, [(lv, n) for lv in range(1, 6) for n in range(6, 66, 2)]),
    "gears": (gears, gears_count, [(g, s) for g in range(2, 41) for s in (1, 2, 3)]),
    "mount": (mount, mount_count, [(L,) for L in range(5, 11)]),
    "rings": (rings, rings_count, [(m, n) for m in range(2, 16) for n in (8, 10, 12, 16, 20, 24)]),
    "teapot": (teapot, teapot_count, [(n,) for n in range(8, 130)]),
    "tetra": (tetra, tetra_count, [(L,) for L in range(4, 10)]),
    "tree": (tree, tree_count, [(d,) for d in range(4, 15)]),
}
