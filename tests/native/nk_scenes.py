# SPDX-License-Identifier: GPL-3.0-or-later
"""Scene and ray generators for the native tests (numpy only, deterministic seeds)."""
import numpy as np


def random_soup(n, seed=1, size=0.08):
    """n random triangles of edge about `size` in the unit cube."""
    rng = np.random.default_rng(seed)
    centers = rng.random((n, 1, 3))
    V = (centers + (rng.random((n, 3, 3)) - 0.5) * size).reshape(-1, 3).astype(np.float32)
    return V, np.arange(3 * n, dtype=np.int32).reshape(n, 3)


def uv_sphere(rings=24, segments=48, radius=1.0, center=(0, 0, 0)):
    """Closed UV sphere with shared vertices (poles are single vertices)."""
    verts = [(0.0, 0.0, radius)]
    for i in range(1, rings):
        th = np.pi * i / rings
        for j in range(segments):
            ph = 2 * np.pi * j / segments
            verts.append((radius * np.sin(th) * np.cos(ph), radius * np.sin(th) * np.sin(ph), radius * np.cos(th)))
    verts.append((0.0, 0.0, -radius))
    tris, south = [], len(verts) - 1
    ring = lambda i, j: 1 + (i - 1) * segments + j % segments
    for j in range(segments):
        tris.append((0, ring(1, j), ring(1, j + 1)))
        tris.append((south, ring(rings - 1, j + 1), ring(rings - 1, j)))
    for i in range(1, rings - 1):
        for j in range(segments):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)
            tris += [(a, d, c), (a, c, b)]
    V = (np.array(verts) + np.asarray(center, float)).astype(np.float32)
    return V, np.array(tris, np.int32)


def torus(major=24, minor=12, R=1.0, r=0.35):
    """Closed torus around the z axis with shared vertices."""
    i, j = np.meshgrid(np.arange(major), np.arange(minor), indexing="ij")
    u, v = 2 * np.pi * i / major, 2 * np.pi * j / minor
    V = np.stack([(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u), r * np.sin(v)], -1)
    idx = lambda a, b: (a % major) * minor + (b % minor)
    tris = []
    for a in range(major):
        for b in range(minor):
            p, q, s, t = idx(a, b), idx(a + 1, b), idx(a + 1, b + 1), idx(a, b + 1)
            tris += [(p, q, s), (p, s, t)]
    return V.reshape(-1, 3).astype(np.float32), np.array(tris, np.int32)


BOX_FACES = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]


def boxes_mesh(boxes):
    """Closed axis-aligned boxes (k,2,3) -> (V, T), 12 triangles per box."""
    verts, tris = [], []
    for lo, hi in boxes:
        base = len(verts)
        for z in (lo[2], hi[2]):
            for y in (lo[1], hi[1]):
                for x in (lo[0], hi[0]):
                    verts.append((x, y, z))
        for a, b, c, d in BOX_FACES:
            tris += [(base + a, base + b, base + c), (base + a, base + c, base + d)]
    return np.array(verts, np.float32), np.array(tris, np.int32)


def meshes(*parts):
    """One mesh of several (vertices, triangles) parts."""
    V, T, base = [], [], 0
    for v, t in parts:
        V.append(v)
        T.append(t + base)
        base += len(v)
    return np.concatenate(V).astype(np.float32), np.concatenate(T).astype(np.int32)


def grid(axis, at, cells):
    """A square of cells x cells quads, two triangles each, over [0, 1]^2 in the plane
    x[axis] = at: triangles flat on that axis."""
    edges = np.linspace(0.0, 1.0, cells + 1)
    quads = []
    for u0, u1 in zip(edges[:-1], edges[1:]):
        for v0, v1 in zip(edges[:-1], edges[1:]):
            corners = np.insert(np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]]), axis, at, axis=1)
            quads.append((corners, np.array([[0, 1, 2], [0, 2, 3]])))
    return meshes(*quads)


def box_city_boxes(blocks=8, seed=7):
    """Floor box (top at z = 0) and buildings on it, as float32 (k,2,3): a scene of split planes.
    Buildings of one column share their x walls, of one row their y walls."""
    rng = np.random.default_rng(seed)
    boxes = [((-1, -1, -1), (blocks + 1, blocks + 1, 0))]
    for i in range(blocks):
        for j in range(blocks):
            h = float(rng.integers(1, 6)) + 0.25 * float(rng.integers(0, 4))
            boxes.append(((i + 0.2, j + 0.2, 0), (i + 0.8, j + 0.8, h)))
    return np.array(boxes, np.float32)


def camera_rays(width, height, eye, target, fov=0.6):
    """Pinhole camera rays (unnormalised directions) from eye towards target."""
    f = np.subtract(target, eye, dtype=np.float64)
    f /= np.linalg.norm(f)
    right = np.cross(f, (0, 0, 1))
    right /= np.linalg.norm(right)
    up = np.cross(right, f)
    xs = (np.arange(width) + 0.5) / width * 2 - 1
    ys = ((np.arange(height) + 0.5) / height * 2 - 1) * height / width
    gx, gy = np.meshgrid(xs, ys)
    D = (f + fov * gx[..., None] * right + fov * gy[..., None] * up).reshape(-1, 3).astype(np.float32)
    O = np.broadcast_to(np.asarray(eye, np.float32), D.shape).copy()
    return O, D


def random_rays(n, lo, hi, seed=2, pad=0.25):
    """Origins in the padded box [lo, hi], directions uniform in a cube (unnormalised)."""
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    ext = hi - lo
    O = lo - pad * ext + rng.random((n, 3)) * (1 + 2 * pad) * ext
    D = rng.random((n, 3)) * 2 - 1
    return O.astype(np.float32), D.astype(np.float32)


def diagonal(V):
    V = np.asarray(V, np.float64)
    return float(np.linalg.norm(V.max(0) - V.min(0)))
