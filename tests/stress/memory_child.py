# SPDX-License-Identifier: GPL-3.0-or-later
"""Child process for test_memory.py: builds trees under an address-space limit.

The limit is RLIMIT_AS, what `ulimit -v` sets, applied here in the child after its inputs
exist, so that it bites inside the native build and not in numpy. Prints one line per
attempt ("<limit MiB> <outcome>") and flushes, so that a crash shows where it happened.

    python memory_child.py big                  # 2M triangles, 64 MiB of headroom
    python memory_child.py sweep MAX_MIB STEP   # 5k triangles, headroom 0..MAX_MIB
"""
import os
import resource
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from stress_scenes import random_rays, triangle_soup  # noqa: E402

import sightline_kd as sk  # noqa: E402

MIB = 1 << 20


def address_space():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmSize in /proc/self/status")


def attempt(headroom, work):
    """Runs work() with `headroom` bytes of address space left; returns the outcome's name."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    resource.setrlimit(resource.RLIMIT_AS, (address_space() + headroom, hard))
    try:
        work()
        outcome = "ok"
    except MemoryError:
        outcome = "MemoryError"
    except Exception as e:  # anything else is reported by name and message
        outcome = f"{type(e).__name__}: {e}"
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
    print(headroom // MIB, outcome, flush=True)
    return outcome


def main():
    mode = sys.argv[1]
    # Load the library and warm up without threads before measuring the address space.
    sk.KDTree(*triangle_soup(100), threads=1)
    if mode == "big":
        vertices, triangles = triangle_soup(2_000_000, seed=5)
        for threads in (1, None):
            attempt(64 * MIB, lambda: sk.KDTree(vertices, triangles, threads=threads))
    else:
        vertices, triangles = triangle_soup(5_000, seed=6)
        origins, directions = random_rays(20_000, seed=7)

        def build_and_query():
            tree = sk.KDTree(vertices, triangles, threads=2)
            tree.intersect(origins, directions, threads=2)

        max_mib, step = int(sys.argv[2]), int(sys.argv[3])
        for headroom in range(0, max_mib * MIB, step * MIB):
            attempt(headroom, build_and_query)
    # Still fully usable after the failures: a normal build and query.
    tree = sk.KDTree(*triangle_soup(1_000, seed=8))
    origins, directions = random_rays(1_000, seed=9)
    hits = tree.intersect(origins, directions)
    print("recovered", int(hits.hit.sum()), flush=True)


if __name__ == "__main__":
    main()
