# SPDX-License-Identifier: GPL-3.0-or-later
"""The engines the benchmark compares, behind one small interface.

    e = Engine(...); e.build(V, T) -> dict(build_s, bytes, stats)
    e.run(rays) -> Result (t and prim for closest hit, occ for occluded), timed by the caller.
The Embree C harness runs in its own process and times itself (warm-up plus median).
"""
import json
import os
import subprocess
import statistics
import time
from dataclasses import dataclass

import numpy as np

from . import report

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "build", "bench")


@dataclass
class Result:
    t: np.ndarray = None     # float32, inf on a miss
    prim: np.ndarray = None  # int32, -1 on a miss
    occ: np.ndarray = None   # bool

    @property
    def hit(self):
        return self.occ if self.occ is not None else self.prim >= 0


def _bounds(rays):
    tmin = np.broadcast_to(np.float32(rays.tmin), (len(rays),))
    tmax = np.broadcast_to(np.float32(rays.tmax), (len(rays),))
    return tmin, tmax


class Sightline:
    def __init__(self, algorithm="ta_b", threads=1, label=None, time_build=True, **build_options):
        self.algorithm, self.threads, self.options, self.label = algorithm, threads, build_options, label
        self.time_build = time_build  # False: no one-core builds to time (a tree another engine times)
        self.tree = None

    @property
    def name(self):
        return self.label or f"sightline {self.algorithm.upper().replace('_', '')}"

    def build(self, V, T, share_with=None):
        import sightline_kd as sk
        if share_with is not None and share_with.tree is not None and share_with.options == self.options:
            self.tree, self.build_info = share_with.tree, share_with.build_info
            return self.build_info
        t0, c0 = time.perf_counter(), time.process_time()
        self.tree = sk.KDTree(V, T, **self.options)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        st = self.tree.stats
        # build_cpu_s: CPU seconds of all threads (independent of the machine's load)
        self.build_info = dict(build_s=st["build_seconds"], build_wall_s=wall, build_cpu_s=cpu, bytes=st["bytes"], stats=st)
        if self.options.get("threads") is None and self.time_build:
            # the same tree on one core: its thread-CPU time is the build target's measure, the
            # median of three builds like every other time here (one build's time varies by up
            # to 1.4x between runs: 2.99, 2.40 and 2.20 s per million on room-97k); the bench
            # times it twice more later in the run (one_core_build_s, Bench.retime_builds)
            self.build_info["build_1core_s"] = statistics.median(self.one_core_build_s(V, T) for _ in range(3))
        return self.build_info

    def one_core_build_s(self, V, T):
        """Thread-CPU seconds of one build of this engine's tree with threads=1."""
        import sightline_kd as sk
        c0 = time.thread_time()
        sk.KDTree(V, T, **{**self.options, "threads": 1}).close()
        return time.thread_time() - c0

    def run(self, rays):
        return trace(self.tree, rays, self.algorithm, self.threads)


class SightlineIndependent(Sightline):
    """`copies` independent one-thread TA_B calls on the same rays at once, each in a Python
    thread (ctypes lets go of the GIL during the call). Nothing is shared but the tree, so
    what they lose against one call alone is the machine's: its cores' shared caches, memory
    and clock, and on a virtual machine the host's other guests. Their throughput over one
    call's is the most any threading could reach here. The rows count every copy's rays
    (run.py scales its speed by `copies`)."""

    def __init__(self, copies):
        super().__init__("ta_b", threads=copies, label=report.INDEPENDENT)
        self.copies = copies

    def run(self, rays):
        import threading
        results = [None] * self.copies

        def one(i):
            results[i] = trace(self.tree, rays, "ta_b", 1)
        workers = [threading.Thread(target=one, args=(i,)) for i in range(1, self.copies)]
        for w in workers:
            w.start()
        one(0)
        for w in workers:
            w.join()
        return results[0]


def trace(tree, rays, algorithm, threads):
    """One ray set through a sightline_kd tree, by the set's query."""
    if rays.query == "intersect":
        h = tree.intersect(rays.O, rays.D, tmin=rays.tmin, tmax=rays.tmax, algorithm=algorithm, threads=threads)
        return Result(t=h.t, prim=h.prim)
    return Result(occ=tree.occluded(rays.O, rays.D, tmin=rays.tmin, tmax=rays.tmax, algorithm=algorithm,
                                    threads=threads))


class Embreex:
    name = "embreex"
    threads = 1

    def __init__(self, robust=True):
        self.robust = robust

    def applies(self, rays):
        return True

    def build(self, V, T, share_with=None):
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh
        t0 = time.perf_counter()
        self.scene = rtcore_scene.EmbreeScene(robust=self.robust)
        TriangleMesh(self.scene, V, T)
        # Embree builds lazily on the first query: one empty-ish query forces the build
        self.scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32))
        self.build_info = dict(build_s=time.perf_counter() - t0, bytes=None, stats={})
        return self.build_info

    def run(self, rays):
        if rays.tmin != 0:
            raise ValueError("embreex fixes tnear at 0")
        dists = np.full(len(rays), rays.tmax, np.float32) if np.isfinite(rays.tmax) else None
        if rays.query == "intersect":
            out = self.scene.run(rays.O, rays.D, dists=dists, output=1)
            prim = out["primID"].astype(np.int32)
            t = np.where(prim >= 0, out["tfar"], np.inf).astype(np.float32)
            return Result(t=t, prim=prim)
        occ = self.scene.run(rays.O, rays.D, dists=dists, query="OCCLUDED")
        return Result(occ=np.asarray(occ) == 0)


class EmbreexInSightlineOrder(Embreex):
    """embreex on the ray sets that sightline_kd traces in an order of its own (camera rays by
    tiles, shadow rays sorted: KDTree.trace_order on the scene's sightline tree), handed over
    in that order, arranged once outside the timing; the answers are put back in the set's
    order, which the timing includes (a fancy index, about 1 % of a run)."""
    name = "embreex, Sightline's order"

    def __init__(self, robust=True):
        super().__init__(robust)
        self._last = (None, None, None)  # (ray set, order, reordered copy or None)

    def build(self, V, T, share_with=None):
        if share_with is None or share_with.tree is None:
            raise ValueError("needs the scene's sightline tree (share_with) for its ray order")
        self.order_tree = share_with.tree
        return super().build(V, T)

    def _order(self, rays):
        # Kept for the last set only, and by the set itself, not its id(): a freed set's id can
        # come back as the next scene's.
        if self._last[0] is not rays:
            import copy
            order = self.order_tree.trace_order(rays.O, rays.D)
            moved = None
            if not np.array_equal(order, np.arange(len(order))):
                moved = copy.copy(rays)
                moved.O, moved.D = np.ascontiguousarray(rays.O[order]), np.ascontiguousarray(rays.D[order])
            self._last = (rays, order, moved)
        return self._last[1:]

    def applies(self, rays):
        return self._order(rays)[1] is not None  # random rays keep their order

    def run(self, rays):
        order, moved = self._order(rays)
        res = super().run(moved)
        if res.occ is not None:
            occ = np.empty_like(res.occ)
            occ[order] = res.occ
            return Result(occ=occ)
        t, prim = np.empty_like(res.t), np.empty_like(res.prim)
        t[order], prim[order] = res.t, res.prim
        return Result(t=t, prim=prim)


def write_scene(folder, V, T):
    os.makedirs(folder, exist_ok=True)
    np.ascontiguousarray(V, np.float32).tofile(os.path.join(folder, "V.f32"))
    np.ascontiguousarray(T, np.int32).tofile(os.path.join(folder, "T.i32"))


def write_rays(folder, rays):
    tmin, tmax = _bounds(rays)
    np.ascontiguousarray(rays.O, np.float32).tofile(os.path.join(folder, "O.f32"))
    np.ascontiguousarray(rays.D, np.float32).tofile(os.path.join(folder, "D.f32"))
    np.ascontiguousarray(tmin, np.float32).tofile(os.path.join(folder, "tmin.f32"))
    np.ascontiguousarray(tmax, np.float32).tofile(os.path.join(folder, "tmax.f32"))


class EmbreeC:
    """Embree's C API (Debian's libembree3) through bench/embree_harness/embree_bench."""

    def __init__(self, threads=1, robust=True, runs=5):
        self.threads, self.robust, self.runs = threads, robust, runs
        self.name = "Embree C API"

    def run_folder(self, folder, query):
        exe = os.path.join(BIN, "embree_bench")
        out = subprocess.run([exe, folder, query, str(self.threads), str(self.runs), str(int(self.robust))],
                             capture_output=True, text=True, check=True)
        info = json.loads(out.stdout.strip().splitlines()[-1])
        if query == "intersect":
            t = np.fromfile(os.path.join(folder, "embree_t.f32"), np.float32)
            prim = np.fromfile(os.path.join(folder, "embree_prim.i32"), np.int32)
            return info, Result(t=t, prim=prim)
        return info, Result(occ=np.fromfile(os.path.join(folder, "embree_occ.u8"), np.uint8).astype(bool))


class Mathutils:
    """Blender's mathutils BVHTree.ray_cast, one ray per Python call, on a sample of the rays."""
    name = "mathutils BVHTree"
    threads = 1

    def build(self, V, T, share_with=None):
        import bpy  # noqa: F401  (mathutils ships inside the bpy module)
        from mathutils.bvhtree import BVHTree
        t0 = time.perf_counter()
        self.bvh = BVHTree.FromPolygons(V.tolist(), T.tolist(), all_triangles=True)
        self.build_info = dict(build_s=time.perf_counter() - t0, bytes=None, stats={})
        return self.build_info

    def run(self, rays):
        from mathutils import Vector
        O, D = rays.O.astype(np.float64), rays.D.astype(np.float64)
        length = np.linalg.norm(D, axis=1)
        reach = length * rays.tmax if np.isfinite(rays.tmax) else np.full(len(D), 1.0e30)
        t = np.full(len(O), np.inf, np.float32)
        prim = np.full(len(O), -1, np.int32)
        cast = self.bvh.ray_cast
        for i in range(len(O)):
            loc, nrm, idx, dist = cast(Vector(O[i]), Vector(D[i]), reach[i])
            if idx is not None:
                prim[i] = idx
                t[i] = dist / length[i]
        if rays.query == "intersect":
            return Result(t=t, prim=prim)
        return Result(occ=prim >= 0)
