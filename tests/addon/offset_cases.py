# SPDX-License-Identifier: GPL-3.0-or-later
"""Hard cases for shadow rays that start on a surface, and a float64 oracle.

Run `python tests/addon/offset_cases.py` (in the bpy venv, with the library built) to print the
table quoted in README ("Shadow-ray origins"); test_offset.py asserts on the same numbers.
"""
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _grid(n, size, z=0.0):
    xs = np.linspace(-size / 2, size / 2, n)
    v = np.array([(x, y, z) for y in xs for x in xs])
    t = []
    for j in range(n - 1):
        for i in range(n - 1):
            a, b, c, d = j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i
            t += [(a, b, c), (a, c, d)]
    return v, np.array(t)


def _box(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = np.array([(x, y, z) for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)], float)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    return v, np.array([tri for a, b, c, d in quads for tri in ((a, b, c), (a, c, d))])


def _sphere(rings=16, segments=32):
    v = [(0, 0, 1.0)]
    for r in range(1, rings):
        th = np.pi * r / rings
        for s in range(segments):
            ph = 2 * np.pi * s / segments
            v.append((np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)))
    v.append((0, 0, -1.0))
    t = []
    for s in range(segments):
        t.append((0, 1 + s, 1 + (s + 1) % segments))
    for r in range(rings - 2):
        for s in range(segments):
            a = 1 + r * segments + s
            b = 1 + r * segments + (s + 1) % segments
            t += [(a, a + segments, b), (b, a + segments, b + segments)]
    last = len(v) - 1
    for s in range(segments):
        a = 1 + (rings - 2) * segments + s
        t.append((a, last, 1 + (rings - 2) * segments + (s + 1) % segments))
    return np.array(v), np.array(t)


def _merge(*parts):
    vs, ts, off = [], [], 0
    for v, t in parts:
        vs.append(v)
        ts.append(t + off)
        off += len(v)
    return np.concatenate(vs), np.concatenate(ts)


def cases():
    """name -> (vertices, triangles, light position, receivers (vertex ids), tangent margin).

    The margin leaves out receivers whose light direction is that close (in cosine) to the
    tangent plane: on a faceted approximation of a curved surface the terminator itself is
    ambiguous (lit by the smooth surface, behind its own facets)."""
    floor_v, floor_t = _grid(21, 4.0)
    box = _box((-0.5, -0.5, 0.5), (0.5, 0.5, 1.5))
    v, t = _merge((floor_v, floor_t), box)
    out = {"floor under box": (v, t, np.array([0.3, 0.2, 4.0]), np.arange(len(floor_v)), 0.0)}
    sv, st = _sphere()
    out["sphere self-shadow"] = (sv, st, np.array([3.0, 1.0, 2.0]), np.arange(len(sv)), 0.2)
    wall_v, wall_t = _grid(21, 4.0)
    wall_v = wall_v[:, [2, 0, 1]] + [0.0, 0.0, 2.0]  # the plane x = 0, z in [0, 4]
    v, t = _merge(_grid(21, 4.0), (wall_v, wall_t))
    out["floor meets wall, grazing light"] = (v, t, np.array([2.0, 0.3, 0.05]), np.arange(len(v)), 0.0)
    return out


SCALES = {"unit": (1.0, 0.0), "tiny (x1e-5)": (1e-5, 0.0), "huge (x1e5)": (1e5, 0.0), "far (+1e4)": (1.0, 1e4)}


def oracle(v, t, origins, target, ids, rel=1e-5):
    """float64: (blocked, certain) for segments origin -> target, ignoring triangles that share
    the origin vertex. Uncertain when a hit or miss is within `rel` of a triangle edge or end."""
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    e1, e2 = b - a, c - a
    blocked = np.zeros(len(origins), bool)
    certain = np.ones(len(origins), bool)
    for k, (o, vid) in enumerate(zip(origins, ids)):
        d = target - o
        p = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, p)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            s = o - a
            u = np.einsum("ij,ij->i", s, p) * inv
            q = np.cross(s, e1)
            w = (q @ d) * inv
            tt = np.einsum("ij,ij->i", e2, q) * inv
        own = (t == vid).any(axis=1)
        ok = (np.abs(det) > 0) & ~own
        with np.errstate(invalid="ignore"):
            bary = np.minimum(np.minimum(u, w), 1 - u - w)
        strict = ok & (bary > rel) & (tt > rel) & (tt < 1 - rel)
        loose = ok & (bary > -rel) & (tt > -rel) & (tt < 1 + rel)
        blocked[k] = strict.any()
        certain[k] = strict.any() or not loose.any()
    return blocked, certain


def measure(sk, offset_module, methods=("normal", "epsilon", "skip")):
    """{(case, scale): {method: (wrong, certain receivers)}}"""
    table = {}
    for name, (v0, t, light0, ids, tangent) in cases().items():
        n0 = _normals(v0, t)
        to_light = light0 - v0[ids]
        cosine = np.einsum("ij,ij->i", n0[ids], to_light) / np.linalg.norm(to_light, axis=1)
        clear = np.abs(cosine) >= tangent
        for scale_name, (s, shift) in SCALES.items():
            v = (v0 * s + shift).astype(np.float32)
            light = light0 * s + shift
            v64 = v.astype(np.float64)
            tree = sk.KDTree(v, t.astype(np.int32))
            origins = v64[ids]
            blocked, certain = oracle(v64, t, origins, light, ids)
            certain &= clear
            row = {}
            for m in methods:
                got = offset_module.occluded_from_surface(
                    tree, origins, n0[ids], np.broadcast_to(light, origins.shape), True, 1.0, m,
                    receiver_ids=ids, triangles=t.astype(np.int32))
                wrong = int(np.count_nonzero((np.asarray(got, bool) != blocked) & certain))
                row[m] = (wrong, int(certain.sum()))
            table[(name, scale_name)] = row
    return table


def _normals(v, t):
    n = np.zeros_like(v)
    face = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    for k in range(3):
        np.add.at(n, t[:, k], face)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


if __name__ == "__main__":
    sys.path.insert(0, os.path.join(ROOT, "native", "python"))
    sys.path.insert(0, ROOT)
    import importlib.util
    import sightline_kd as sk
    spec = importlib.util.spec_from_file_location("offset", os.path.join(ROOT, "addon", "core", "offset.py"))
    offset = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(offset)
    print("| case | scale | normal offset | fixed epsilon 1e-4 | skip own faces |")
    print("|---|---|---|---|---|")
    for (name, scale), row in measure(sk, offset).items():
        cells = " | ".join(f"{w} / {n}" for w, n in (row[m] for m in ("normal", "epsilon", "skip")))
        print(f"| {name} | {scale} | {cells} |")
