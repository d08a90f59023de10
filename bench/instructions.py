# SPDX-License-Identifier: GPL-3.0-or-later
"""`make bench-instructions`: instructions per ray, sightline against Embree's C API, on the
same rays, counted by callgrind (exact and repeatable on a shared machine, where times move).

    python -m bench.instructions [--scenes balls:10000,city:10000] [--rays 20000] [--out FILE] [--keep DIR]
    python -m bench.instructions --folders-only DIR [--scenes ...] [--rays N]   # for lib_ab, the probes

For each scene and ray set of the benchmark (bench/rays.py) it counts the instructions inside
sightline's sl_intersect / sl_occluded (the C API call on one thread: ray set-up, packets,
traversal, triangle tests; build/bench/trace) and inside Embree's rtcIntersect1 / rtcOccluded1
(build/bench/embree_bench, robust mode as in the benchmark; the harness's own loop around the
calls is not counted). It prints a markdown table and writes it to --out when given.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

from . import engines, rays, scenes

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "build", "bench")
DEFAULT_SCENES = "balls:10000,city:10000,room:100000,grass:10000,tetra:65536"


def count_instructions(command, collect):
    """Instructions callgrind counts inside the functions `collect` (their callees included)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "callgrind.out")
        args = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"]
        args += [f"--toggle-collect={name}" for name in collect]
        run = subprocess.run(args + command, capture_output=True, text=True)
        if run.returncode != 0:
            raise RuntimeError(f"{' '.join(command)} failed under callgrind:\n{run.stderr[-2000:]}")
        with open(out) as f:
            for line in f:
                m = re.match(r"(summary|totals):\s+(\d+)", line)
                if m:
                    return int(m.group(2))
    raise RuntimeError(f"no instruction count in callgrind's output for {' '.join(command)}")


def measure(scene_specs, ray_count, keep=None):
    """One row per (scene, ray set). With `keep`, each set's folder stays there as
    keep/<scene>-<rays> for callgrind runs by hand; else all is written to a temporary folder."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for folder, scene, rs in write_folders(scene_specs, ray_count, keep or tmp):
            query, n = rs.query, len(rs)
            sl_collect = ["sl_intersect" if query == "intersect" else "sl_occluded"]
            row = dict(scene=scene.label, rays=rs.name)
            for alg in ("ta_b", "ta_b_single"):
                row[alg] = count_instructions([os.path.join(BIN, "trace"), folder, query, alg], sl_collect) / n
            embree_collect = ["rtcIntersect1" if query == "intersect" else "rtcOccluded1"]
            row["embree"] = count_instructions([os.path.join(BIN, "embree_bench"), folder, query, "1", "1", "1"],
                                               embree_collect) / n
            rows.append(row)
            print(f"  {row['scene']} {row['rays']}: {row['ta_b']:.0f} / {row['ta_b_single']:.0f} / "
                  f"{row['embree']:.0f}", flush=True)
    return rows


def table(rows, lanes):
    head = (f"| scene | rays | sightline TA_B ({lanes}-ray packets where rays allow) | sightline one ray at a time "
            "| Embree C API (robust) | sightline / Embree |")
    lines = [head, "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {r['rays']} | {r['ta_b']:,.0f} | {r['ta_b_single']:,.0f} | {r['embree']:,.0f} "
                     f"| {r['ta_b'] / r['embree']:.2f} |")
    return "\n".join(lines)


def parse_scenes(text):
    specs = []
    for item in text.split(","):
        name, _, size = item.partition(":")
        if name not in scenes.NAMES or not size.isdigit():
            sys.exit(f"bad scene {item!r}: want name:triangles with name one of {', '.join(scenes.NAMES)}")
        specs.append((name, int(size)))
    return specs


def write_folders(scene_specs, ray_count, root):
    """Every ray set of the scenes as root/<scene>-<rays> folders; yields (folder, scene, ray set)."""
    for name, size in scene_specs:
        scene = scenes.load(name, size)
        for rs in rays.standard_sets(scene, ray_count):
            folder = os.path.join(root, f"{scene.label}-{rs.name}")
            engines.write_scene(folder, scene.V, scene.T)
            engines.write_rays(folder, rs)
            yield folder, scene, rs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default=DEFAULT_SCENES, help="name:triangles, comma-separated")
    ap.add_argument("--rays", type=int, default=20_000, help="rays per set")
    ap.add_argument("--out", help="also write the table here")
    ap.add_argument("--keep", help="write the ray folders here (DIR/<scene>-<rays>) and keep them")
    ap.add_argument("--folders-only", metavar="DIR",
                    help="only write the ray folders to DIR (no callgrind), for build/bench/lib_ab and the probes")
    args = ap.parse_args(argv)
    if args.rays < 1:
        sys.exit(f"--rays must be at least 1, got {args.rays}")
    specs = parse_scenes(args.scenes)
    if args.folders_only:
        for folder, _, rs in write_folders(specs, args.rays, args.folders_only):
            print(folder, rs.query)
        return
    if not shutil.which("valgrind"):
        sys.exit("valgrind is not installed: `make bench-instructions` installs it (Debian's valgrind)")
    for exe in ("trace", "embree_bench"):
        if not os.path.exists(os.path.join(BIN, exe)):
            sys.exit(f"build/bench/{exe} is missing: run `make bench-instructions`")
    import sightline_kd
    lanes = sightline_kd.packet_lanes()
    rows = measure(specs, args.rays, args.keep)
    text = (f"Instructions per ray (callgrind, {args.rays} rays per set, 1 thread, sightline with "
            f"{lanes}-lane packets):\n\n" + table(rows, lanes))
    print(text)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
