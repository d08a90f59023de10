# SPDX-License-Identifier: GPL-3.0-or-later
"""Build option leaf_cost: the SAH's price of entering a leaf with triangles, beyond their tests.
A higher price makes fewer, larger leaves; it changes the tree, never the answers: the same hits
and t as any other tree, and TA_B still exact on the split-plane hard cases."""
import pytest

import nk_city
import nk_oracle
import nk_scenes
import sightline_kd as sk


@pytest.fixture(scope="module")
def torus():
    return nk_scenes.torus(96, 48)


def test_a_dearer_leaf_gives_fewer_larger_leaves(torus):
    V, T = torus
    stats = [sk.KDTree(V, T, leaf_cost=c).stats for c in (0.0, 1.0, 4.0)]
    leaves = [s["leaves"] - s["empty_leaves"] for s in stats]
    assert leaves[0] > leaves[1] > leaves[2]
    assert stats[0]["bytes"] > stats[2]["bytes"]
    per_leaf = [s["triangle_refs"] / (s["leaves"] - s["empty_leaves"]) for s in stats]
    assert per_leaf[0] < per_leaf[2]
    assert sk.default_build_options()["leaf_cost"] == 1.0


@pytest.mark.parametrize("leaf_cost", [0.0, 4.0])
def test_same_answers_as_the_default_tree(torus, leaf_cost):
    V, T = torus
    O, D = nk_scenes.camera_rays(80, 60, (0.5, -2.5, 1.5), (0, 0, 0))
    R, S = nk_scenes.random_rays(5000, V.min(0), V.max(0), seed=5)
    nk_oracle.assert_same_answers(V, T, sk.KDTree(V, T), sk.KDTree(V, T, leaf_cost=leaf_cost), ((O, D), (R, S)))


@pytest.mark.parametrize("fam", ["floor", "walls", "floor_in_plane", "wall_in_plane"])
def test_coarse_tree_keeps_ta_b_exact_on_split_planes(fam):
    nk_city.assert_ta_b_exact(fam, lambda V, T, _: sk.KDTree(V, T, leaf_cost=4.0))
