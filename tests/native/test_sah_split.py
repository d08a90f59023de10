# SPDX-License-Identifier: GPL-3.0-or-later
"""The build's sweep takes the SAH's cheapest plane: with max_depth=1 the tree is one split and
two leaves, and its SAH cost must be that of the cheapest of all candidate planes, found here by
brute force in float64. The sweep skips chunks of planes that a bound says cannot win (build.cpp,
cost_bound); a bound that is not one would lose the cheapest plane and fail these."""
import numpy as np
import pytest

import nk_scenes
import sightline_kd as sk

EMPTY_CUT_SHARE = 0.25  # build.cpp, kEmptyCutShare


def cheapest_plane_sah(V, T, o):
    """The SAH cost (without the empty bonus, as stats report it) of the plane the SAH prefers,
    over every triangle bound strictly inside the scene box on every axis. Triangles here are
    never flat on an axis and number more than 32 (no duplicate cost)."""
    P = V[T].astype(np.float64)
    tri_lo, tri_hi = P.min(1), P.max(1)
    lo, hi = V.min(0).astype(np.float64), V.max(0).astype(np.float64)
    ext = hi - lo
    area = 2.0 * (ext[0] * ext[1] + ext[1] * ext[2] + ext[2] * ext[0])
    n = len(T)
    ct, ci, cl, bonus = o["traversal_cost"], o["intersection_cost"], o["leaf_cost"], 1.0 - o["empty_bonus"]
    best_cost, best_sah = np.inf, None
    for k in range(3):
        e1, e2 = ext[(k + 1) % 3], ext[(k + 2) % 3]
        cap, rim = 2.0 * e1 * e2 / area, 2.0 * (e1 + e2) / area
        p = np.unique(np.concatenate([tri_lo[:, k], tri_hi[:, k]]))
        p = p[(p > lo[k]) & (p < hi[k])]
        left = np.searchsorted(np.sort(tri_lo[:, k]), p, "left").astype(np.float64)  # min < p
        right = n - np.searchsorted(np.sort(tri_hi[:, k]), p, "right").astype(np.float64)  # max > p
        pl, pr = cap + rim * (p - lo[k]), cap + rim * (hi[k] - p)
        sah = ct + pl * (cl * (left > 0) + ci * left) + pr * (cl * (right > 0) + ci * right)
        wide = EMPTY_CUT_SHARE * ext[k]
        empty_wide = ((left == 0) & (p - lo[k] >= wide)) | ((right == 0) & (hi[k] - p >= wide))
        cost = np.where(empty_wide, bonus * sah, sah)
        i = int(np.argmin(cost))
        if cost[i] < best_cost:
            best_cost, best_sah = cost[i], sah[i]
    return best_sah


def stretched_soup(n, seed, scale):
    V, T = nk_scenes.random_soup(n, seed=seed, size=0.05)
    return (V * np.asarray(scale, np.float32)).astype(np.float32), T


# Long lists (many chunks of 64 events an axis) whose cheapest plane lies on each axis in turn,
# and a shape where the axes nearly tie.
SCENES = {
    "cube": lambda: stretched_soup(3000, 1, (1, 1, 1)),
    "long_x": lambda: stretched_soup(3000, 2, (4, 1, 1)),
    "long_y": lambda: stretched_soup(3000, 3, (1, 4, 1)),
    "long_z": lambda: stretched_soup(3000, 4, (1, 1, 4)),
    "slab": lambda: stretched_soup(2000, 5, (2, 2, 0.3)),
}


@pytest.mark.parametrize("name", sorted(SCENES))
def test_the_root_split_is_the_cheapest_plane(name):
    V, T = SCENES[name]()
    tree = sk.KDTree(V, T, max_depth=1, threads=1)
    stats = tree.stats
    assert stats["leaves"] == 2 and stats["empty_leaves"] == 0
    expected = cheapest_plane_sah(V, T, tree.options)
    assert stats["sah_cost"] == pytest.approx(expected, rel=1e-9)
