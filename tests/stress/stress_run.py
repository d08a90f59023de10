# SPDX-License-Identifier: GPL-3.0-or-later
"""`make stress`: a 10M-triangle build (time, peak memory) and 100M rays in chunks with
progress, written to bench/results/stress.md for the README. Not part of `make test`.

    python tests/stress/stress_run.py --triangles 10000000 --rays 100000000 --out bench/results/stress.md
"""
import argparse
import os
import platform
import resource
import sys
import threading
import time

import numpy as np

import sightline_kd as sk

MIB = 1 << 20


def rss_bytes():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def peak_rss_bytes():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB


def soup(count, seed=1, chunk=1_000_000):
    """Random small triangles in the unit cube, written in chunks so that generating them
    leaves no temporary larger than a chunk (the peak we measure is the build's)."""
    rng = np.random.default_rng(seed)
    size = 3.0 / np.sqrt(count)  # keeps the soup about as see-through at every count
    vertices = np.empty((3 * count, 3), np.float32)
    for begin in range(0, count, chunk):
        n = min(chunk, count - begin)
        centers = rng.random((n, 1, 3), dtype=np.float32)
        corners = centers + (rng.random((n, 3, 3), dtype=np.float32) - 0.5) * np.float32(size)
        vertices[3 * begin:3 * (begin + n)] = corners.reshape(-1, 3)
    triangles = np.arange(3 * count, dtype=np.int32).reshape(-1, 3)
    return vertices, triangles


def rays(count, rng, kind="random"):
    """random: from a sphere around the cube to a point inside it, through the whole soup.
    short: segments of length ~0.02 inside the cube (as shadow rays to a nearby light), so
    the rate measures the batch machinery over 100M rays rather than the soup's depth."""
    if kind == "short":
        start = rng.random((count, 3), dtype=np.float32)
        return start, (rng.normal(size=(count, 3)) * 0.01).astype(np.float32)
    start = rng.normal(size=(count, 3)).astype(np.float32)
    start = 0.5 + 1.5 * start / np.linalg.norm(start, axis=1, keepdims=True)
    target = rng.random((count, 3), dtype=np.float32)
    return start, target - start


def progress_printer(label, total, state, interval=5.0):
    """Prints rays done and the running rate every `interval` seconds until state['stop']."""
    def run():
        while not state.get("stop"):
            time.sleep(interval)
            done = state["before"] + state["progress"].done
            elapsed = state["native_seconds"] + (time.perf_counter() - state["call_start"])
            print(f"  {label}: {done / 1e6:7.1f}M / {total / 1e6:.0f}M rays, "
                  f"{done / max(elapsed, 1e-9) / 1e6:.2f} Mrays/s", file=sys.stderr, flush=True)
    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=10_000_000)
    ap.add_argument("--rays", type=int, default=100_000_000)
    ap.add_argument("--chunk", type=int, default=1_000_000)
    ap.add_argument("--out", default="bench/results/stress.md")
    ap.add_argument("--ray-kind", choices=("random", "short"), default="random",
                    help="random: through the whole soup; short: segments of length ~0.02 (t <= 1)")
    ap.add_argument("--ray-seconds", type=float, default=0,
                    help="stop casting after this many seconds (0: cast all --rays); the report says how many were cast")
    args = ap.parse_args()

    print(f"stress: generating {args.triangles:,} triangles", file=sys.stderr, flush=True)
    vertices, triangles = soup(args.triangles)
    input_bytes = vertices.nbytes + triangles.nbytes
    rss_before = rss_bytes()
    peak_before = peak_rss_bytes()

    print("stress: building (all cores)", file=sys.stderr, flush=True)
    t0, cpu0 = time.perf_counter(), time.process_time()
    tree = sk.KDTree(vertices, triangles)
    build_seconds = time.perf_counter() - t0
    build_cpu = time.process_time() - cpu0
    peak_after = peak_rss_bytes()
    rss_tree = rss_bytes()
    stats = tree.stats
    build_peak_extra = max(0, peak_after - rss_before)
    print(f"stress: built in {build_seconds:.1f} s, peak RSS {peak_after / MIB:.0f} MiB "
          f"(+{build_peak_extra / MIB:.0f} MiB over the inputs), tree {stats['bytes'] / MIB:.0f} MiB",
          file=sys.stderr, flush=True)
    # The inputs' own copy can go: the tree keeps what it needs.
    del vertices, triangles

    rng = np.random.default_rng(2)
    state = {"before": 0, "native_seconds": 0.0, "call_start": time.perf_counter(), "progress": sk.Progress()}
    printer = progress_printer("rays", args.rays, state)
    hits = 0
    wall0 = time.perf_counter()
    cast, cpu_seconds = 0, 0.0
    for begin in range(0, args.rays, args.chunk):
        if args.ray_seconds and time.perf_counter() - wall0 > args.ray_seconds:
            break
        n = min(args.chunk, args.rays - begin)
        origins, directions = rays(n, rng, args.ray_kind)
        progress = sk.Progress()
        state.update(progress=progress, before=begin, call_start=time.perf_counter())
        cpu0 = time.process_time()
        result = tree.intersect(origins, directions, tmax=1.0 if args.ray_kind == "short" else np.inf,
                                progress=progress)
        state["native_seconds"] += time.perf_counter() - state["call_start"]
        cpu_seconds += time.process_time() - cpu0
        assert progress.done == n
        hits += int(np.count_nonzero(result.prim >= 0))
        cast += n
    state["stop"] = True
    wall_seconds = time.perf_counter() - wall0
    native_seconds = state["native_seconds"]
    peak_end = peak_rss_bytes()

    mtri = args.triangles / 1e6
    rows = [
        ("machine", f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
                    f"{platform.system()} {platform.release()}"),
        ("scene", f"random triangle soup, {args.triangles:,} triangles (size 3/sqrt(n) in the unit cube)"),
        ("build (all cores)", f"{build_seconds:.1f} s wall ({build_seconds / mtri:.2f} s per million triangles), "
                              f"{build_cpu:.1f} s CPU"),
        ("peak RSS during build", f"{peak_after / MIB:,.0f} MiB, of which inputs {input_bytes / MIB:,.0f} MiB"),
        ("peak memory per million triangles", f"{build_peak_extra / MIB / mtri:.1f} MiB above the inputs "
                                              f"({peak_after / MIB / mtri:.1f} MiB in all)"),
        ("tree size", f"{stats['bytes'] / MIB:,.0f} MiB ({stats['bytes'] / args.triangles:.1f} bytes per triangle), "
                      f"{stats['nodes']:,} nodes, depth {stats['max_depth']}, {stats['triangle_refs']:,} refs"),
        ("RSS with the tree built", f"{rss_tree / MIB:,.0f} MiB"),
        ("rays", f"{cast:,} of {args.rays:,} closest-hit rays ({args.ray_kind}) cast"
                 + (f" (stopped by --ray-seconds {args.ray_seconds:.0f})" if cast < args.rays else "")
                 + f", in chunks of {args.chunk:,}, all cores, with progress"),
        ("rays per second", f"{cast / native_seconds / 1e6:.3f} Mrays/s over {cast / 1e6:.1f}M rays "
                            f"({native_seconds:.0f} s in intersect, {wall_seconds:.0f} s wall with ray generation)"),
        ("rays per CPU second", f"{cast / max(cpu_seconds, 1e-9) / 1e6:.3f} Mrays per CPU-second "
                                f"(load-independent; {cpu_seconds:.0f} CPU-s over {os.cpu_count()} cores)"),
        ("hits", f"{hits / max(cast, 1):.1%} of rays"),
        ("peak RSS at the end", f"{peak_end / MIB:,.0f} MiB"),
    ]
    lines = ["# Stress run", "", f"`make stress` on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
             "the machine is shared with other jobs, so wall-clock rates depend on its load "
             f"(load average at the end: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores); "
             "CPU-second rates do less.", "",
             "| measure | value |", "|---|---|"] + [f"| {k} | {v} |" for k, v in rows]
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"stress: wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
