# SPDX-License-Identifier: GPL-3.0-or-later
"""The build's sweep takes the SAH's cheapest plane, checked against a Python build with the
builder's rules that costs every plane: with max_depth=1 (the root's split and two leaves) on
large soups and on triangles lying in planes, and whole small trees. The sweep skips chunks of
planes that a bound says cannot win (build.cpp, cost_bound); a bound 3 % too high loses the
cheapest plane on three of the root scenes."""
import numpy as np
import pytest

import nk_scenes
import sightline_kd as sk


def stretched_soup(n, seed, scale):
    V, T = nk_scenes.random_soup(n, seed=seed, size=0.05)
    return (V * np.asarray(scale, np.float32)).astype(np.float32), T


# A greedy top-down SAH build in Python with the builder's rules (build.cpp: find_split,
# consider, classify, the leaf rule; a triangle's box in a node is its own box cut to the node's
# voxel, as with perfect_splits=False), in the builder's arithmetic and order of planes, and its
# SAH cost as stats report it. Every plane of a node is costed: nothing is passed over.
EMPTY_CUT_SHARE = 0.25  # build.cpp, kEmptyCutShare
DUPLICATES_PRICED_UP_TO = 32  # build.cpp, kDuplicatesPricedUpTo


def reference_sah_cost(V, T, o):
    P = V[T]
    tri_lo, tri_hi = P.min(1), P.max(1)  # float32
    ct, ci, cl = o["traversal_cost"], o["intersection_cost"], o["leaf_cost"]
    bonus = 1.0 - o["empty_bonus"]

    def area(lo, hi):
        dx, dy, dz = (float(hi[k]) - float(lo[k]) for k in range(3))
        return 2.0 * (dx * dy + dy * dz + dz * dx)

    def leaf_cost(n):
        return cl + ci * float(n) if n else 0.0

    def find_split(lo, hi, blo, bhi):
        n = len(blo)
        best = (np.inf, -1, 0.0, True)  # cost, axis, position, planar left
        a = area(lo, hi)
        if not (a > 0.0 and np.isfinite(a)):
            return best
        inv = 1.0 / a
        dup = o["duplicate_cost"] if n <= DUPLICATES_PRICED_UP_TO else 0.0
        for k in range(3):
            vlo, vhi = float(lo[k]), float(hi[k])
            if not vhi > vlo:
                continue
            e1 = float(hi[(k + 1) % 3]) - float(lo[(k + 1) % 3])
            e2 = float(hi[(k + 2) % 3]) - float(lo[(k + 2) % 3])
            cap, rim = 2.0 * e1 * e2 * inv, 2.0 * (e1 + e2) * inv
            wide = EMPTY_CUT_SHARE * (vhi - vlo)
            flat = blo[:, k] == bhi[:, k]
            starts, ends, at = np.sort(blo[~flat, k]), np.sort(bhi[~flat, k]), np.sort(blo[flat, k])
            positions = np.unique(np.concatenate([blo[:, k], bhi[:, k]]))
            # At each position: triangles that start or lie before it, lie in it, end or lie after it.
            before = np.searchsorted(starts, positions, "left") + np.searchsorted(at, positions, "left")
            in_plane = np.searchsorted(at, positions, "right") - np.searchsorted(at, positions, "left")
            after = len(ends) - np.searchsorted(ends, positions, "right") + len(at) - np.searchsorted(at, positions, "right")
            for p, nl, n_planar, nr in zip(positions, before.tolist(), in_plane.tolist(), after.tolist()):
                dp = float(p)
                if vlo < dp < vhi:
                    for left_side, left, right in ((True, nl + n_planar, nr), (False, nl, nr + n_planar)):
                        if not left_side and n_planar == 0:
                            continue
                        le, re = dp - vlo, vhi - dp
                        pl, pr = cap + rim * le, cap + rim * re
                        cost = ct + ci * (pl * float(left) + pr * float(right))
                        cost += cl * ((pl if left > 0 else 0.0) + (pr if right > 0 else 0.0)) + dup * float(left + right - n)
                        if (left == 0 and le >= wide) or (right == 0 and re >= wide):
                            cost *= bonus
                        if cost < best[0]:
                            best = (cost, k, p, left_side)
                elif n_planar > 0:
                    at_lo = dp == vlo
                    rest = nr if at_lo else nl
                    cost = ct + ci * (cap * float(n_planar) + float(nr) if at_lo else float(nl) + cap * float(n_planar))
                    cost += cl * (cap + (1.0 if rest > 0 else 0.0))
                    if cost < best[0]:
                        best = (cost, k, p, at_lo)
        return best

    root_lo, root_hi = tri_lo.min(0), tri_hi.max(0)
    root_area = area(root_lo, root_hi)
    total = 0.0
    stack = [(np.arange(len(T)), root_lo.copy(), root_hi.copy(), 0)]
    while stack:
        ids, lo, hi, depth = stack.pop()
        blo, bhi = np.maximum(tri_lo[ids], lo), np.minimum(tri_hi[ids], hi)  # the box cut to the voxel
        weight = area(lo, hi) / root_area
        n = len(ids)
        split = (np.inf, -1, 0.0, True)
        if n > max(0, o["max_leaf_size"]) and depth < o["max_depth"]:
            split = find_split(lo, hi, blo, bhi)
        if split[1] < 0 or not split[0] < leaf_cost(n):
            total += weight * leaf_cost(n)
            continue
        total += weight * ct
        _, k, s, planar_left = split
        flat = blo[:, k] == bhi[:, k]
        at_plane = flat & (blo[:, k] == s)
        left = np.where(at_plane, planar_left, bhi[:, k] <= s) | (~flat & (blo[:, k] < s) & (bhi[:, k] > s))
        right = np.where(at_plane, not planar_left, blo[:, k] >= s) | (~flat & (blo[:, k] < s) & (bhi[:, k] > s))
        left_hi, right_lo = hi.copy(), lo.copy()
        left_hi[k] = right_lo[k] = s
        stack.append((ids[right], right_lo, hi, depth + 1))
        stack.append((ids[left], lo, left_hi, depth + 1))
    return total


# Long lists (many chunks of 64 events an axis) whose cheapest plane lies on each axis in turn,
# a shape where the axes nearly tie, and triangles lying in planes: a floor in the scene box's
# low z face, whose cut-off is the cheapest plane, and a wall across the soup, the cheapest
# plane with the wall's triangles sent right.
SCENES = {
    "cube": lambda: stretched_soup(3000, 1, (1, 1, 1)),
    "long_x": lambda: stretched_soup(3000, 2, (4, 1, 1)),
    "long_y": lambda: stretched_soup(3000, 3, (1, 4, 1)),
    "long_z": lambda: stretched_soup(3000, 4, (1, 1, 4)),
    "slab": lambda: stretched_soup(2000, 5, (2, 2, 0.3)),
    "floor": lambda: nk_scenes.meshes(nk_scenes.random_soup(300, seed=8, size=0.05), nk_scenes.grid(2, -0.5, 15)),
    "wall": lambda: nk_scenes.meshes(stretched_soup(300, 10, (1, 1, 1)), nk_scenes.grid(0, 0.6, 12)),
}


@pytest.mark.parametrize("name", sorted(SCENES))
def test_the_root_split_is_the_cheapest_plane(name):
    V, T = SCENES[name]()
    tree = sk.KDTree(V, T, max_depth=1, threads=1)
    stats = tree.stats
    assert stats["leaves"] == 2 and stats["empty_leaves"] == 0
    assert stats["sah_cost"] == pytest.approx(reference_sah_cost(V, T, tree.options), rel=1e-9)


# Whole small trees: every node's choice, the empty bonus and the cut-offs included, not only
# the root's. (A bound a few events or 1 % too high is not caught by these soups: their cheapest
# planes win by more, and most of their nodes are one chunk, which the bound never passes over.
# The build_probe hashes of the bench scenes are the finer check: such a bound changes those
# trees.)
SMALL_SCENES = {
    "cube_200": lambda: stretched_soup(200, 11, (1, 1, 1)),
    "long_400": lambda: stretched_soup(400, 12, (3, 1, 0.5)),
    "flat_300": lambda: stretched_soup(300, 13, (1, 2, 0.1)),
    "wall_150": lambda: nk_scenes.meshes(stretched_soup(150, 14, (1, 1, 1)), nk_scenes.grid(0, 0.6, 4)),
}


@pytest.mark.parametrize("name", sorted(SMALL_SCENES))
def test_every_split_of_a_small_tree_is_the_cheapest_plane(name):
    V, T = SMALL_SCENES[name]()
    tree = sk.KDTree(V, T, perfect_splits=False, max_depth=20, threads=1)
    assert tree.stats["max_depth"] > 6
    assert tree.stats["sah_cost"] == pytest.approx(reference_sah_cost(V, T, tree.options), rel=1e-9)
