# SPDX-License-Identifier: GPL-3.0-or-later
"""`make bench`: speed against error for every (scene, rays, engine, settings), side by side.

    python -m bench.run [--quick] [--scenes balls,city] [--rays N] [--runs N] [--no-sweep]

Every engine answers the same rays in one process (the Embree C harness in a child process,
timing itself the same way): one warm-up, then the median of --runs runs, the engines
interleaved run by run so that the machine's drift hits them alike.
"""
import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time

import numpy as np

from . import engines, machine, oracle, rays, report, scenes

LEAN = report.LEAN
RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")

QUICK = dict(sizes={name: [10_000] for name in scenes.NAMES}, rays=20_000, runs=5, oracle_sample=20_000,
             mathutils_sample=300, mathutils_max_tris=20_000, sweep_scenes=[("city", 10_000)], sweep="short",
             sweep_rays=10_000, bake=False)
# three sizes for two SPD scenes, two for the rest: a 1M-triangle scene costs about 40 s here
BIG = ("balls", "tetra")
FULL = dict(sizes={**{name: [10_000, 100_000] + ([1_000_000] if name in BIG else []) for name in scenes.SPD_NAMES},
                   **{name: [10_000, 100_000] for name in ("suzanne", "city", "grass", "room")}},
            rays=50_000, runs=5, oracle_sample=20_000, mathutils_sample=1000, mathutils_max_tris=120_000,
            sweep_scenes=[("balls", 100_000), ("city", 100_000)], sweep="full", sweep_rays=20_000, bake=True)


def sightline_available():
    try:
        import sightline_kd
        sightline_kd.version()
        return True
    except (ImportError, OSError) as exc:
        print(f"sightline_kd not available ({exc}); measuring the other engines only", file=sys.stderr)
        return False


def timed(engine_list, rs, runs):
    """Warm-up once, then `runs` interleaved rounds.

    Returns {engine: (median wall s, median thread-CPU s, result)}. The CPU time of the calling
    thread is what a single-threaded engine really spent: on this shared 2-core machine other
    jobs steal wall time by the second, so the 1-thread ratios use it (multi-threaded runs can
    only be judged by wall time)."""
    out = {}
    for e in engine_list:
        out[e] = [[], [], [], e.run(rs)]
    for _ in range(runs):
        for e in engine_list:
            p0, c0, t0 = time.process_time(), time.thread_time(), time.perf_counter()
            e.run(rs)
            out[e][0].append(time.perf_counter() - t0)
            out[e][1].append(time.thread_time() - c0)
            out[e][2].append(time.process_time() - p0)
    return {e: (statistics.median(w), statistics.median(c), res, statistics.median(p))
            for e, (w, c, p, res) in out.items()}


# The triangle test's precision: t from the triangle's plane in float (as Embree takes it)
# instead of the plane in double with its careful path for the hard cases (the default).
FAST_T_SWEEP = "float32 t (precise_t=0)"
EXACT_EDGES_SWEEP = "exact edges (exact_edges=1)"


def sweep_settings(kind):
    base = [("default", {})]
    if kind == "short":
        return base + [("Ci=6", dict(intersection_cost=6.0)), ("no perfect splits", dict(perfect_splits=False)),
                       (FAST_T_SWEEP, dict(precise_t=False)), (EXACT_EDGES_SWEEP, dict(exact_edges=True))]
    # the defaults are traversal 1, intersection 0.4, leaf 1, duplicate 0.2, empty bonus 0.5, leaf size 1
    return base + [
        ("Ci=0.3", dict(intersection_cost=0.3)),
        ("Ci=0.75", dict(intersection_cost=0.75)),
        ("Ci=1.5", dict(intersection_cost=1.5)),
        ("Ci=3", dict(intersection_cost=3.0)),
        ("Ci=6", dict(intersection_cost=6.0)),
        ("Ci=20", dict(intersection_cost=20.0)),
        ("Ci=80 (pbrt)", dict(intersection_cost=80.0)),
        ("Ct=15 Ci=20 (Mitsuba)", dict(traversal_cost=15.0, intersection_cost=20.0)),
        ("leaf cost 0 (the SAH before 2026-12-21)", dict(leaf_cost=0.0)),
        ("leaf cost 2", dict(leaf_cost=2.0)),
        ("duplicate cost 0 (the plain SAH, before 2026-12-22)", dict(duplicate_cost=0.0)),
        ("duplicate cost 1", dict(duplicate_cost=1.0)),
        ("empty bonus 0", dict(empty_bonus=0.0)),
        ("empty bonus 0.8", dict(empty_bonus=0.8)),
        ("leaf=2", dict(max_leaf_size=2)),
        ("leaf=4", dict(max_leaf_size=4)),
        ("no perfect splits", dict(perfect_splits=False)),
        (FAST_T_SWEEP, dict(precise_t=False)),
        (EXACT_EDGES_SWEEP, dict(exact_edges=True)),
    ]


def shuffled_triangles(T, seed=0):
    """T's rows in a random order (the same each run)."""
    return np.ascontiguousarray(T[np.random.default_rng(seed).permutation(len(T))])


class Bench:
    def __init__(self, cfg, args):
        self.cfg, self.args = cfg, args
        self.rows = []
        self.offset_rows = []
        self.have_sightline = sightline_available()
        self.cores = os.cpu_count() or 1
        self.work = tempfile.mkdtemp(prefix="sightline-bench-")
        self.timed_builds = []  # (scene, engine) whose one-core build retime_builds times again

    def row(self, scene, rs, engine_name, threads, settings, mrays, build, err, note=""):
        r = dict(scene=scene.label, family=scene.name, triangles=len(scene.T), rays=rs.name, n_rays=len(rs),
                 engine=engine_name, threads=threads, settings=settings, mrays=mrays,
                 build_s=build.get("build_s"), build_cpu_s=build.get("build_cpu_s"), bytes=build.get("bytes"),
                 build_1core_s=build.get("build_1core_s"),
                 note=note, **err)
        r["bytes_per_tri"] = r["bytes"] / max(1, len(scene.T)) if r["bytes"] else None
        self.rows.append(r)
        return r

    def engines_for(self, scene):
        eng = []
        if self.have_sightline:
            for alg in ("ta_b", "ta_a"):
                eng.append(engines.Sightline(alg, threads=1))
                if self.cores > 1:
                    eng.append(engines.Sightline(alg, threads=self.cores))
            # TA_B without packets: what packets give, and TA_B against TA_A ray for ray
            eng.append(engines.Sightline("ta_b_single", threads=1))
            # A tree built for the number of rays each set has (expected_rays)
            eng.append(engines.Sightline("ta_b", threads=1, label=LEAN, expected_rays=float(self.cfg["rays"])))
            # The float32 t (precise_t=False): the same tree, so its build is not timed again
            eng.append(engines.Sightline("ta_b", threads=1, label=report.FAST_T, time_build=False, precise_t=False))
            # Exact edges (exact_edges=True): the same tree again
            eng.append(engines.Sightline("ta_b", threads=1, label=report.EXACT_EDGES, time_build=False,
                                         exact_edges=True))
            if self.cores > 1:  # the machine's own ceiling for threads: independent calls at once
                eng.append(engines.SightlineIndependent(self.cores))
        eng.append(engines.Embreex())
        if self.have_sightline:
            eng.append(engines.EmbreexInSightlineOrder())
        return eng

    def scene(self, name, size):
        t0 = time.perf_counter()
        scene = scenes.load(name, size)
        folder = os.path.join(self.work, scene.label)
        engines.write_scene(folder, scene.V, scene.T)
        eng = self.engines_for(scene)
        builds = {}
        first = None
        for e in eng:
            try:
                shares = isinstance(e, (engines.Sightline, engines.EmbreexInSightlineOrder))
                builds[e] = e.build(scene.V, scene.T, share_with=first if shares else None)
                if isinstance(e, engines.Sightline) and first is None:
                    first = e
            except Exception as exc:  # a failing engine is reported, not fatal
                print(f"  {e.name}: build failed: {exc}", file=sys.stderr)
        eng = [e for e in eng if e in builds]
        if first is not None and "build_1core_s" in first.build_info:
            self.timed_builds.append((scene, first))
        mu = None
        if len(scene.T) <= self.cfg["mathutils_max_tris"] and not self.args.no_mathutils:
            mu = engines.Mathutils()
            builds[mu] = mu.build(scene.V, scene.T)
        for rs in rays.standard_sets(scene, self.cfg["rays"]):
            self.ray_set(scene, folder, rs, eng, builds, mu)
        print(f"  {scene.label}: {time.perf_counter() - t0:.1f} s", flush=True)

    def ray_set(self, scene, folder, rs, eng, builds, mu):
        engines.write_rays(folder, rs)
        eng = [e for e in eng if not hasattr(e, "applies") or e.applies(rs)]
        timing = timed(eng, rs, self.cfg["runs"])
        n = len(rs)
        sample = np.arange(n) if n <= self.cfg["oracle_sample"] else np.sort(
            np.random.default_rng(0).choice(n, self.cfg["oracle_sample"], replace=False))
        verdict = oracle.brute(folder, rs, sample)
        results = {e: timing[e][2] for e in eng}
        c_rows = []
        for th in sorted({1, self.cores}):
            try:
                info, res = engines.EmbreeC(threads=th, runs=self.cfg["runs"]).run_folder(folder, rs.query)
                c_rows.append((th, info, res))
            except Exception as exc:
                print(f"  Embree C harness failed: {exc}", file=sys.stderr)
        # the nearest hit the engines show is there: catches one that passes through a surface
        nearest = None
        if rs.query == "intersect":
            nearest = oracle.nearest_hit(scene.V, scene.T, rs,
                                         [r.prim for r in list(results.values()) + [r for _, _, r in c_rows]])
        ref = ref_cpu = None
        for e in eng:
            if type(e) is engines.Embreex:
                ref, ref_cpu = n / timing[e][0] / 1e6, n / timing[e][1] / 1e6
        for e in eng:
            mrays = n * getattr(e, "copies", 1) / timing[e][0] / 1e6
            err = oracle.measure(scene.V, scene.T, rs, results[e], verdict, nearest)
            r = self.row(scene, rs, e.name, e.threads, "default", mrays, builds[e], err)
            r["vs_embreex"] = mrays / ref if ref else None
            if e.threads == 1:
                r["mrays_cpu"] = n / timing[e][1] / 1e6
                r["vs_embreex_cpu"] = r["mrays_cpu"] / ref_cpu if ref_cpu else None
            # CPU seconds of all the process's threads: with several threads, the work they did
            # in all; against the 1-thread CPU time it shows the cost of threading, whatever the load
            r["process_cpu_s"] = timing[e][3]
        for th, info, res in c_rows:
            err = oracle.measure(scene.V, scene.T, rs, res, verdict, nearest)
            r = self.row(scene, rs, "Embree C API", th, f"robust, {info['version']}", info["mrays"],
                         dict(build_s=info["build_s"]), err)
            r["vs_embreex"] = info["mrays"] / ref if ref else None
            if th == 1:
                r["mrays_cpu"] = info["mrays_cpu"]
                r["vs_embreex_cpu"] = info["mrays_cpu"] / ref_cpu if ref_cpu else None
        if mu is not None:
            m = min(self.cfg["mathutils_sample"], n)
            sub = rays.RaySet(rs.name, rs.query, rs.O[sample[:m]], rs.D[sample[:m]], rs.tmin, rs.tmax)
            t0, c0 = time.perf_counter(), time.thread_time()
            res = mu.run(sub)
            mrays = m / (time.perf_counter() - t0) / 1e6
            mrays_cpu = m / (time.thread_time() - c0) / 1e6
            sub_verdict = oracle.Verdict(np.arange(m), verdict.t[:m], verdict.prim[:m], verdict.flag[:m])
            err = oracle.measure(scene.V, scene.T, sub, res, sub_verdict, None)
            r = self.row(scene, sub, mu.name, 1, f"Python loop, {m} rays", mrays, builds[mu], err)
            r["vs_embreex"] = mrays / ref if ref else None
            r["mrays_cpu"] = mrays_cpu
            r["vs_embreex_cpu"] = mrays_cpu / ref_cpu if ref_cpu else None

    def retime_builds(self, rounds=2):
        """Times each scene's default one-core build once per round, the rounds after the last
        scene, and reports the median of three times in the run: the scene's own (the median of
        its three builds then) and these. A slow spell of the shared machine lasts seconds to
        minutes and would slow all three builds of one scene; in one run at 316f1a0 it put
        tree-115k at 3.57 s per million against 2.19 to 2.26 for the same library before and
        after it.

        The same triangles in a random order are built three times, beside these: a build whose
        speed depends on ids following space (each event reading its triangle's flags at a
        random index, be6282c) shows up there, as no scene in the order it is generated in can
        show it."""
        late = [[] for _ in self.timed_builds]
        shuffled = [[] for _ in self.timed_builds]
        orders = [shuffled_triangles(scene.T) for scene, _ in self.timed_builds]
        for k in range(rounds + 1):  # each scene's two orders back to back
            for times, mixed, order, (scene, e) in zip(late, shuffled, orders, self.timed_builds):
                if k < rounds:
                    times.append(e.one_core_build_s(scene.V, scene.T))
                mixed.append(e.one_core_build_s(scene.V, order))
        for times, mixed, (scene, e) in zip(late, shuffled, self.timed_builds):
            first = e.build_info["build_1core_s"]
            e.build_info["build_1core_s"] = statistics.median([first, *times])
            mixed_s = statistics.median(mixed)
            for r in self.rows:  # the rows took the first figure when they were made
                if r["scene"] != scene.label:
                    continue
                if r.get("build_1core_s") == first:
                    r["build_1core_s"] = e.build_info["build_1core_s"]
                r["build_1core_shuffled_s"] = mixed_s

    def sweep(self):
        if not self.have_sightline:
            return
        for name, size in self.cfg["sweep_scenes"]:
            scene = scenes.load(name, size)
            folder = os.path.join(self.work, scene.label)
            engines.write_scene(folder, scene.V, scene.T)
            sets = rays.standard_sets(scene, self.cfg["sweep_rays"])
            ref = engines.Embreex()
            ref.build(scene.V, scene.T)
            verdicts = []
            for rs in sets:
                engines.write_rays(folder, rs)
                n = len(rs)
                sample = np.arange(min(n, self.cfg["oracle_sample"]))
                verdicts.append(oracle.brute(folder, rs, sample))
            for label, opts in sweep_settings(self.cfg["sweep"]):
                e = engines.Sightline("ta_b", threads=1, **opts)
                try:
                    b = e.build(scene.V, scene.T)
                except Exception as exc:
                    print(f"  sweep {label}: build failed: {exc}", file=sys.stderr)
                    continue
                for rs, verdict in zip(sets, verdicts):
                    timing = timed([e, ref], rs, self.cfg["runs"])
                    mrays = len(rs) / timing[e][0] / 1e6
                    err = oracle.measure(scene.V, scene.T, rs, timing[e][2], verdict, None)
                    r = self.row(scene, rs, e.name, 1, label, mrays, b, err)
                    r["vs_embreex"] = mrays / (len(rs) / timing[ref][0] / 1e6)
                    r["mrays_cpu"] = len(rs) / timing[e][1] / 1e6
                    r["vs_embreex_cpu"] = timing[ref][1] / timing[e][1]
                    r["sweep"] = True
                    st = b["stats"]
                    r["note"] = f"depth {st['max_depth']}, leaves {st['leaves']}, refs/tri {st['triangle_refs'] / max(1, st['triangles']):.2f}, SAH {st['sah_cost']:.1f}"
            print(f"  sweep {scene.label} done", flush=True)

    def offsets(self):
        """Shadow-ray offset strategies against the intended answer (exact surface point, source
        triangle skipped): wrong shadows (self-hits) and light leaks per engine."""
        for name, size in self.cfg["sweep_scenes"][:2]:
            scene = scenes.load(name, size)
            folder = os.path.join(self.work, scene.label)
            engines.write_scene(folder, scene.V, scene.T)
            eng = self.engines_for(scene)
            eng = [e for e in eng if e.threads == 1 and not isinstance(e, engines.EmbreexInSightlineOrder)]
            first = None
            for e in eng:
                e.build(scene.V, scene.T, share_with=first if isinstance(e, engines.Sightline) else None)
                first = first or (e if isinstance(e, engines.Sightline) else None)
            for strategy in rays.OFFSETS:
                rs = rays.shadow(scene.V, scene.T, scene.view, self.cfg["sweep_rays"], "point", strategy)
                engines.write_rays(folder, rs)
                idx = np.arange(len(rs))
                intended = oracle.brute(folder, rs, idx, intended=True)
                for e in eng:
                    hit = e.run(rs).hit
                    sure = ~intended.ambiguous
                    self.offset_rows.append(dict(
                        scene=scene.label, offset=strategy, engine=e.name, rays=len(rs),
                        wrong=int(np.count_nonzero(sure & (hit != intended.hit))),
                        false_shadow=int(np.count_nonzero(hit & intended.miss)),
                        light_leak=int(np.count_nonzero(~hit & intended.hit)),
                        ambiguous=int(np.count_nonzero(intended.ambiguous))))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small scenes and few rays: under a minute")
    ap.add_argument("--scenes", help="comma-separated scene names (default: all)")
    ap.add_argument("--sizes", help="comma-separated triangle counts, e.g. 10000,100000")
    ap.add_argument("--rays", type=int, help="rays per set")
    ap.add_argument("--runs", type=int, help="timed runs after the warm-up (median is reported)")
    ap.add_argument("--no-sweep", action="store_true")
    ap.add_argument("--no-mathutils", action="store_true")
    ap.add_argument("--no-bake", action="store_true", help="skip the end-to-end bake against Cycles")
    ap.add_argument("--out", help="results folder (default bench/results; --quick: bench/results/quick)")
    args = ap.parse_args(argv)
    cfg = dict(QUICK if args.quick else FULL)
    if not args.out:  # a quick run must not replace the full results the README shows
        args.out = os.path.join(RESULTS, "quick") if args.quick else RESULTS
    if args.rays:
        cfg["rays"] = args.rays
    if args.runs:
        cfg["runs"] = max(5, args.runs) if not args.quick else args.runs
    names = args.scenes.split(",") if args.scenes else list(cfg["sizes"])
    for n in names:
        if n not in scenes.REGISTRY:
            ap.error(f"unknown scene {n!r}; known: {', '.join(scenes.NAMES)}")
    sizes = {n: ([int(s) for s in args.sizes.split(",")] if args.sizes else cfg["sizes"].get(n, [10_000])) for n in names}

    t0 = time.time()
    info = machine.describe()
    print(machine.summary(info), flush=True)
    info["reference_start"] = machine.host_reference_seconds()
    bench = Bench(cfg, args)
    try:
        for n in names:
            for size in sizes[n]:
                bench.scene(n, size)
        bench.retime_builds()
        if not args.no_sweep:
            bench.sweep()
            if bench.have_sightline:
                bench.offsets()
    finally:
        shutil.rmtree(bench.work, ignore_errors=True)  # ray files: tens of MB per large scene
    bake_result = None
    if cfg["bake"] and not args.no_bake:
        from . import bake
        try:
            bake_result = bake.run_isolated(317)
            print(f"  bake: {bake_result}", flush=True)
        except Exception as exc:
            print(f"  bake failed: {exc}", file=sys.stderr)
    info["reference_end"] = machine.host_reference_seconds()
    info["load_end"] = machine.load()
    info["steal"] = machine.steal_share(info.get("ticks_start"), machine.cpu_ticks())
    info["seconds"] = time.time() - t0
    info["mode"] = "quick" if args.quick else "full"
    paths = report.write(args.out, bench.rows, bench.offset_rows, info, bake_result)
    print(f"done in {info['seconds']:.0f} s: " + ", ".join(paths))


if __name__ == "__main__":
    main()
