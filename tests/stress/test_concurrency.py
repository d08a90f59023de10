# SPDX-License-Identifier: GPL-3.0-or-later
"""Many Python threads querying one tree at once get exactly the serial answers."""
import threading

import numpy as np

from stress_scenes import SANITIZED, random_rays

THREADS = 8
RAYS = 5_000 if SANITIZED else 20_000


def same_hits(a, b):
    # Bitwise: results do not depend on threads or on other queries running.
    return (np.array_equal(a.t.view(np.int32), b.t.view(np.int32)) and np.array_equal(a.prim, b.prim)
            and np.array_equal(a.u.view(np.int32), b.u.view(np.int32))
            and np.array_equal(a.v.view(np.int32), b.v.view(np.int32)))


def test_eight_python_threads_on_one_tree_match_serial(soup_tree):
    origins, directions = random_rays(RAYS)
    # Serial references, one native thread each.
    closest = {alg: soup_tree.intersect(origins, directions, algorithm=alg, threads=1) for alg in ("ta_b", "ta_a")}
    blocked = soup_tree.occluded(origins, directions, tmax=0.9, threads=1)
    assert closest["ta_b"].hit.sum() > RAYS // 4, "the scene must be hit often for the comparison to mean much"

    start = threading.Barrier(THREADS)
    failures = []

    def worker(index):
        try:
            start.wait()
            # Mix queries, algorithms and native thread counts so that everything overlaps.
            alg = ("ta_b", "ta_a")[index % 2]
            native_threads = None if index % 4 < 2 else 1
            for _ in range(2):
                hits = soup_tree.intersect(origins, directions, algorithm=alg, threads=native_threads)
                if not same_hits(hits, closest[alg]):
                    failures.append(f"thread {index}: {alg} intersect differs from serial")
                occ = soup_tree.occluded(origins, directions, tmax=0.9, threads=native_threads)
                if not np.array_equal(occ, blocked):
                    failures.append(f"thread {index}: occluded differs from serial")
        except Exception as e:  # reported below, so a thread's error fails the test
            failures.append(f"thread {index}: {e!r}")

    pool = [threading.Thread(target=worker, args=(i,)) for i in range(THREADS)]
    for t in pool:
        t.start()
    for t in pool:
        t.join()
    assert failures == []


def test_trees_built_concurrently_match_one_built_alone():
    import sightline_kd as sk
    from stress_scenes import triangle_soup
    vertices, triangles = triangle_soup(5_000, seed=3)
    origins, directions = random_rays(5_000, seed=4)
    alone = sk.KDTree(vertices, triangles, threads=1)
    reference = alone.intersect(origins, directions, threads=1)
    stats = {k: v for k, v in alone.stats.items() if k != "build_seconds"}
    built, errors = [None] * 4, []

    def build(i):
        try:
            built[i] = sk.KDTree(vertices, triangles, threads=None if i % 2 else 1)
        except Exception as e:
            errors.append(repr(e))

    pool = [threading.Thread(target=build, args=(i,)) for i in range(4)]
    for t in pool:
        t.start()
    for t in pool:
        t.join()
    assert errors == []
    for tree in built:
        assert {k: v for k, v in tree.stats.items() if k != "build_seconds"} == stats
        assert same_hits(tree.intersect(origins, directions, threads=1), reference)
