# SPDX-License-Identifier: GPL-3.0-or-later
"""Inputs the fuzzer (native/fuzz) found, replayed through the Python API.

Each test states the bug it pins. Float literals are the fuzzer's float32 values, exactly.
"""
import numpy as np

import sightline_kd as sk


def test_overflowing_t_is_not_a_hit_for_occluded_only():
    # A tetrahedron with one vertex at x = -1.7e38 and a ray with a tiny direction: the true
    # hit on triangle 3 is at t = 1.0423 (float64). In the watertight test Az = sz * (p.x - o.x)
    # = 2.1e5 * 1.7e38 overflows float32, so T and t come out +inf. "t <= tmax" accepts
    # t = inf when tmax = inf, so occluded() says blocked, while intersect(), which keeps
    # only hits closer than +inf, says miss. The two queries must agree (and the hit exists).
    vertices = np.array([[-9.99999997e-07, 3.00000011e-06, -1.40000002e-05],
                         [-1.40000002e-05, -1.28749998e-05, -1.35e-05],
                         [-1.70143617e+38, 1.84028323e-40, -1.3375e-05],
                         [9.99999997e-07, 4.99999999e-07, -1.40000002e-05]], np.float32)
    triangles = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]], np.int32)
    origin = np.array([[-7.25000018e-06, -1.32499999e-05, -1.31249999e-05]], np.float32)
    direction = np.array([[-4.71078465e-06, 2.86519662e-06, -4.53431312e-07]], np.float32)
    tree = sk.KDTree(vertices, triangles, threads=1)
    for algorithm in ("ta_b", "ta_a"):
        hits = tree.intersect(origin, direction, algorithm=algorithm)
        blocked = tree.occluded(origin, direction, algorithm=algorithm)
        assert bool(hits.hit[0]) == bool(blocked[0]), (algorithm, hits.t, hits.prim, blocked)
