# SPDX-License-Identifier: GPL-3.0-or-later
"""Build option expected_rays: a tree for a known number of rays stops subdividing where a split
would cost more to build than it saves those rays. Smaller and faster to build, never less
exact: the same answers as the full tree, and TA_B still exact on the split-plane hard cases."""
import numpy as np
import pytest

import nk_city
import nk_oracle
import nk_scenes
import sightline_kd as sk


@pytest.fixture(scope="module")
def sphere():
    return nk_scenes.uv_sphere(96, 192)


def test_fewer_rays_give_a_smaller_tree_and_enough_rays_the_full_one(sphere):
    V, T = sphere
    full = sk.KDTree(V, T).stats
    leaves = []
    for rays in (1e2, 1e4, 1e6):
        st = sk.KDTree(V, T, expected_rays=rays).stats
        leaves.append(st["leaves"])
        assert st["bytes"] <= full["bytes"]
    # Each ray count's tree refines the smaller count's: the split choice does not depend on
    # it, only whether a split is made.
    assert leaves[0] < leaves[1] < leaves[2] <= full["leaves"]
    assert leaves[0] * 20 < full["leaves"]
    huge = sk.KDTree(V, T, expected_rays=1e30).stats
    for key in ("nodes", "leaves", "empty_leaves", "triangle_refs", "bytes", "max_depth"):
        assert huge[key] == full[key], key


@pytest.mark.parametrize("rays", [1.0, 1e3, 1e5])
def test_same_answers_as_the_full_tree(sphere, rays):
    V, T = sphere
    full, lean = sk.KDTree(V, T), sk.KDTree(V, T, expected_rays=rays)
    O, D = nk_scenes.camera_rays(80, 60, (0.4, -3.0, 0.7), (0, 0, 0))
    R, S = nk_scenes.random_rays(5000, V.min(0), V.max(0), seed=4)
    nk_oracle.assert_same_answers(V, T, full, lean, ((O, D), (R, S)))


@pytest.mark.parametrize("fam", ["floor", "walls", "floor_zero+", "walls_zero-", "floor_in_plane", "wall_in_plane"])
def test_lean_tree_keeps_ta_b_exact_on_split_planes(fam):
    lean = nk_city.assert_ta_b_exact(fam, lambda V, T, rays: sk.KDTree(V, T, expected_rays=rays))
    _, V, T = nk_city.city()
    assert lean.stats["leaves"] < sk.KDTree(V, T).stats["leaves"]


@pytest.mark.parametrize("bad", [-1.0, np.nan, np.inf])
def test_bad_expected_rays_is_refused(sphere, bad):
    V, T = sphere
    with pytest.raises(ValueError, match="expected_rays"):
        sk.KDTree(V, T, expected_rays=bad)


def test_expected_rays_must_be_a_number(sphere):
    V, T = sphere
    with pytest.raises(TypeError, match="expected_rays"):
        sk.KDTree(V, T, expected_rays="many")
