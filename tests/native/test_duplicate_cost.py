# SPDX-License-Identifier: GPL-3.0-or-later
"""Build option duplicate_cost: the SAH's price of each triangle a split lists in both children.
Long thin triangles cross many planes, and the plain SAH (duplicate_cost 0) lists each of them in
many leaves; the price makes a smaller tree over them. It changes the tree, never the answers:
the same hits and t as any other tree, and TA_B still exact on the split-plane hard cases."""
import numpy as np
import pytest

import nk_city
import nk_oracle
import nk_scenes
import sightline_kd as sk


def slivers(n=3000, length=0.6, width=0.004, seed=11):
    """n long thin triangles at random orientations in the unit cube, as gears' teeth are."""
    rng = np.random.default_rng(seed)
    base = rng.random((n, 3)) * (1 - length)
    along = rng.normal(size=(n, 3))
    along *= length / np.linalg.norm(along, axis=1, keepdims=True)
    across = np.cross(along, rng.normal(size=(n, 3)))
    across *= width / np.linalg.norm(across, axis=1, keepdims=True)
    V = np.stack([base, base + along, base + across], axis=1).reshape(-1, 3).astype(np.float32)
    return V, np.arange(3 * n, dtype=np.int32).reshape(n, 3)


@pytest.fixture(scope="module")
def sliver_soup():
    return slivers()


def test_the_price_lists_long_triangles_in_fewer_leaves(sliver_soup):
    V, T = sliver_soup
    plain, priced = (sk.KDTree(V, T, duplicate_cost=c, threads=1).stats for c in (0.0, 0.2))
    assert priced["triangle_refs"] < 0.9 * plain["triangle_refs"]
    assert priced["nodes"] < 0.7 * plain["nodes"] and priced["bytes"] < plain["bytes"]
    # By the SAH's own count (which leaves the price out) a ray costs about the same.
    assert priced["sah_cost"] < 1.1 * plain["sah_cost"]
    assert sk.default_build_options()["duplicate_cost"] == pytest.approx(0.2)


def test_no_price_collapses_the_tree(sliver_soup):
    """The price applies only in nodes of at most 32 triangles (build.cpp): above them a split
    that lists most slivers twice still pays off levels further down, so even a price that no
    split can pay leaves the tree's upper levels to the SAH. Priced at every node, this soup's
    root stayed a leaf of 3,000 triangles."""
    V, T = sliver_soup
    plain, extreme = (sk.KDTree(V, T, duplicate_cost=c, threads=1).stats for c in (0.0, 1e30))
    assert extreme["sah_cost"] < 1.2 * plain["sah_cost"]
    assert extreme["nodes"] > 100 and extreme["triangle_refs"] > 0.5 * plain["triangle_refs"]


@pytest.mark.parametrize("duplicate_cost", [0.0, 2.0])
def test_same_answers_as_the_default_tree(sliver_soup, duplicate_cost):
    V, T = sliver_soup
    O, D = nk_scenes.camera_rays(80, 60, (0.5, -1.5, 0.5), (0.5, 0.5, 0.5))
    R, S = nk_scenes.random_rays(5000, V.min(0), V.max(0), seed=5)
    nk_oracle.assert_same_answers(V, T, sk.KDTree(V, T), sk.KDTree(V, T, duplicate_cost=duplicate_cost),
                                  ((O, D), (R, S)))


@pytest.mark.parametrize("fam", ["floor", "walls", "floor_in_plane", "wall_in_plane"])
def test_priced_tree_keeps_ta_b_exact_on_split_planes(fam):
    nk_city.assert_ta_b_exact(fam, lambda V, T, _: sk.KDTree(V, T, duplicate_cost=2.0))
