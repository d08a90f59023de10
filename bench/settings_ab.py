# SPDX-License-Identifier: GPL-3.0-or-later
"""Build settings side by side: TA_B's speed on trees built with each setting, runs interleaved.

    make bench-settings ARGS="--set intersection_cost=0.75 --set empty_bonus=0,max_leaf_size=2 \
        --scenes gears:100000,room:9000"

Every tree traces the bench's four ray sets in turn, round after round, so the machine's drift
falls on all of them alike; each set's time is the median over the rounds (thread-CPU time, 1
thread). The first setting is the defaults; the others are reported as speed relative to it.
make bench's "Build settings" table runs each setting once, after the other; this is the
measurement to choose a default by. With --end-to-end each round builds a tree for each set's
rays (`expected_rays`) and traces them, both on one thread: the trade the lean build weighs.
"""
import argparse
import json
import time

import numpy as np

from . import rays, scenes
from .engines import trace


def parse_setting(text):
    """'intersection_cost=0.75,perfect_splits=false' -> (text, {"intersection_cost": 0.75, ...})."""
    options = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        if not sep:
            raise argparse.ArgumentTypeError(f"{item!r} is not KEY=VALUE")
        try:
            options[key.strip()] = json.loads(value.strip().lower())
        except json.JSONDecodeError:
            raise argparse.ArgumentTypeError(f"{item!r}: the value is not a number, true or false") from None
    return text, options


def measure(scene, settings, n_rays, rounds, algorithm="ta_b", end_to_end=False):
    """Seconds per (setting, ray set), the median over rounds. With end_to_end each round builds
    the tree for the set's rays (expected_rays) and traces them, build and rays on one thread."""
    import sightline_kd as sk
    sets = rays.standard_sets(scene, n_rays)
    trees, builds = [], []
    for _, options in settings:
        c0 = time.thread_time()
        tree = sk.KDTree(scene.V, scene.T, threads=1, **options)
        builds.append((time.thread_time() - c0, tree.stats["bytes"]))
        trees.append(tree)
    seconds = np.zeros((len(trees), len(sets), rounds))
    for r in range(rounds + 1):  # round 0 warms the caches and is not kept
        for j, rs in enumerate(sets):
            for i, tree in enumerate(trees):
                c0 = time.thread_time()
                if end_to_end:
                    with sk.KDTree(scene.V, scene.T, threads=1, expected_rays=len(rs), **settings[i][1]) as lean:
                        trace(lean, rs, algorithm, threads=1)
                else:
                    trace(tree, rs, algorithm, threads=1)
                if r:
                    seconds[i, j, r - 1] = time.thread_time() - c0
    for tree in trees:
        tree.close()
    return sets, builds, np.median(seconds, axis=2)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", action="append", required=True, type=parse_setting, metavar="KEY=VALUE[,KEY=VALUE]",
                    help="KDTree options of one tree to set beside the defaults' (repeat for more)")
    ap.add_argument("--scenes", required=True, help="comma-separated name:triangles, e.g. balls:10000,room:100000")
    ap.add_argument("--rays", type=int, default=50_000, help="rays per set")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--algorithm", default="ta_b", help="ta_b (packets where rays allow), ta_b_single or ta_a")
    ap.add_argument("--end-to-end", action="store_true",
                    help="time a tree built for each set's rays (expected_rays) plus the rays, both on one thread")
    args = ap.parse_args(argv)
    settings = [("default", {})] + args.set
    geomeans = {label: [] for label, _ in settings}
    for item in args.scenes.split(","):
        name, _, size = item.partition(":")
        scene = scenes.load(name, int(size or 10_000))
        sets, builds, med = measure(scene, settings, args.rays, args.rounds, args.algorithm, args.end_to_end)
        n = len(scene.T)
        for i, (label, _) in enumerate(settings):
            speed = med[0] / med[i]
            geomeans[label].append(float(np.exp(np.mean(np.log(speed)))))
            if args.end_to_end:
                cells = "  ".join(f"{rs.name} {med[i, j] * 1e3:.1f} ms ({speed[j]:.2f})" for j, rs in enumerate(sets))
            else:
                cells = "  ".join(f"{rs.name} {len(rs) / med[i, j] / 1e6:.2f} Mrays/s ({speed[j]:.2f})"
                                  for j, rs in enumerate(sets))
            print(f"{scene.label:12s} {label:24s} build {builds[i][0] / n * 1e6:5.2f} s/M  "
                  f"{builds[i][1] / n:6.1f} B/tri  {cells}  geomean {geomeans[label][-1]:.3f}", flush=True)
    for label, values in geomeans.items():
        print(f"{label:24s} speed against the defaults over {len(values)} scenes: geomean "
              f"{np.exp(np.mean(np.log(values))):.3f}, {min(values):.3f} to {max(values):.3f}")


if __name__ == "__main__":
    main()
