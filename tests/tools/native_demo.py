# SPDX-License-Identifier: GPL-3.0-or-later
"""Native-only demo: a generated scene, camera and shadow rays with TA_B, TA_A and embreex."""
import platform
import time

import numpy as np

import sightline_kd as sk


def box_city(blocks=12, seed=7):
    """Axis-aligned boxes on a floor: a scene full of split planes."""
    rng = np.random.default_rng(seed)
    verts, tris = [], []
    def add_box(lo, hi):
        base = len(verts)
        for z in (lo[2], hi[2]):
            for y in (lo[1], hi[1]):
                for x in (lo[0], hi[0]):
                    verts.append((x, y, z))
        faces = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
        for a, b, c, d in faces:
            tris.append((base + a, base + b, base + c))
            tris.append((base + a, base + c, base + d))
    add_box((-1, -1, -1), (blocks + 1, blocks + 1, 0))
    for i in range(blocks):
        for j in range(blocks):
            h = float(rng.integers(1, 8))
            add_box((i + 0.2, j + 0.2, 0), (i + 0.8, j + 0.8, h))
    return np.array(verts, np.float32), np.array(tris, np.int32)


def camera_rays(width, height, eye, target):
    forward = np.subtract(target, eye, dtype=np.float64)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, (0, 0, 1)); right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    xs = (np.arange(width) + 0.5) / width * 2 - 1
    ys = (np.arange(height) + 0.5) / height * 2 - 1
    gx, gy = np.meshgrid(xs, ys * height / width)
    d = forward + gx[..., None] * right * 0.6 + gy[..., None] * up * 0.6
    d = d.reshape(-1, 3).astype(np.float32)
    return np.broadcast_to(np.asarray(eye, np.float32), d.shape).copy(), d


def timed(fn, repeats=3):
    best = []
    for _ in range(repeats):
        t0 = time.perf_counter(); out = fn(); best.append(time.perf_counter() - t0)
    return out, float(np.median(best))


def main():
    import embreex.mesh_construction as mc
    import embreex.rtcore_scene as rs
    V, T = box_city()
    tree, build_s = timed(lambda: sk.KDTree(V, T), 1)
    s = tree.stats
    print(f"machine: {platform.processor() or platform.machine()}, {__import__('os').cpu_count()} cores")
    print(f"scene: box city, {len(T)} triangles; tree: {s['nodes']} nodes, depth {s['max_depth']}, "
          f"{s['bytes'] / len(T):.1f} bytes/triangle, built in {build_s * 1e3:.1f} ms")
    scene = rs.EmbreeScene(); mc.TriangleMesh(scene, V, T)
    O, D = camera_rays(640, 360, (-4.0, -5.0, 9.0), (6.0, 6.0, 0.0))
    hits = tree.intersect(O, D)
    ground = hits.hit
    P = (O + D * np.where(ground, hits.t, 0)[:, None])[ground]
    light = np.array([3.0, 2.0, 15.0], np.float32)
    SO = P.astype(np.float32); SD = (light - SO).astype(np.float32)
    print(f"{'rays':<8} {'engine':<18} {'Mrays/s':>8} {'disagree':>10}")
    for label, o, d, occl in (("camera", O, D, False), ("shadow", SO, SD, True)):
        tmin = 1e-4 if occl else 0.0
        tmax = 1.0 if occl else np.inf
        if occl:
            ref, te = timed(lambda: scene.run(o + d * tmin, d, dists=np.full(len(o), tmax - tmin, np.float32),
                                              query="OCCLUDED") == 0)
        else:
            ref, te = timed(lambda: scene.run(o, d))
        print(f"{label:<8} {'embreex':<18} {len(o) / te / 1e6:8.2f} {'-':>10}")
        for alg in ("ta_b", "ta_a"):
            for threads in (1, None):
                if occl:
                    out, ts = timed(lambda: tree.occluded(o, d, tmin=tmin, tmax=tmax, algorithm=alg, threads=threads))
                    dis = np.mean(out != ref)
                else:
                    out, ts = timed(lambda: tree.intersect(o, d, algorithm=alg, threads=threads))
                    dis = np.mean((out.prim >= 0) != (ref >= 0))
                name = f"{alg} {'1 thread' if threads == 1 else 'all cores'}"
                print(f"{label:<8} {name:<18} {len(o) / ts / 1e6:8.2f} {dis:10.2e}")


if __name__ == "__main__":
    main()
