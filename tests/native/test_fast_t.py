# SPDX-License-Identifier: GPL-3.0-or-later
"""The build option precise_t=False: a hit's t from the triangle's plane in float (as
Embree computes it) instead of the plane in double. Hit or miss still comes from
the watertight edge test and the traversal is TA_B's, so the answers stay exact against the
float64 oracle wherever t is not needed to float precision; only t itself is rougher. The
packets' lanes repeat the single ray's float operations (test_packets runs both ways, on
split-plane shadow segments too)."""
import numpy as np
import pytest

import nk_oracle
import nk_scenes
import sightline_kd as sk

F32 = np.float32


# Eye and target per scene (conftest's scenes), the far sphere seen from as near as the sphere.
VIEWS = {
    "sphere": ((0.3, -3.0, 0.4), (0.0, 0.0, 0.0)),
    "torus": ((0.5, -2.5, 1.5), (0.0, 0.0, 0.0)),
    "box_city": ((-3.0, -2.5, 6.0), (4.0, 4.0, 0.0)),
    "soup": ((0.5, -1.5, 0.5), (0.5, 0.5, 0.5)),
    "far_sphere": ((1e4 + 0.3, -1e4 - 3.0, 5e3 + 0.4), (1e4, -1e4, 5e3)),
}


def camera(name):
    return nk_scenes.camera_rays(64, 48, *VIEWS[name])


@pytest.mark.parametrize("name", ["sphere", "torus", "box_city", "soup", "far_sphere"])
def test_fast_t_is_exact_against_the_float64_oracle(name, scene_by_name):
    s = scene_by_name(name)
    tree = sk.KDTree(s.V, s.T, precise_t=False)
    O, D = camera(name)
    hits = tree.intersect(O, D)
    assert 0.05 < hits.hit.mean() < 1.0
    # Hit or miss exact, t within 1e-5 of the scene's size, and any other triangle a tie.
    nk_oracle.check_against_oracle(s.V, s.T, O, D, hits)
    assert np.array_equal(tree.occluded(O, D), hits.hit)


@pytest.mark.parametrize("name", ["sphere", "box_city", "soup"])
def test_fast_t_changes_only_t(name, scene_by_name):
    """Against the default tree over the same triangles: the same triangles hit (ties aside, where
    the two t differ by float rounding), t within float rounding of the plane's t, and t not
    bit for bit the default's (the option takes effect)."""
    s = scene_by_name(name)
    O, D = camera(name)
    precise = s.tree.intersect(O, D)
    fast = sk.KDTree(s.V, s.T, precise_t=False).intersect(O, D)
    assert np.array_equal(fast.hit, precise.hit)
    same = fast.prim == precise.prim
    assert same.mean() > 0.999
    both = precise.hit & same
    rel = np.abs(fast.t[both].astype(np.float64) - precise.t[both]) / precise.t[both]
    assert rel.max() < 1e-4 and np.percentile(rel, 99) < 2e-6
    assert (fast.t[both] != precise.t[both]).any()
    # A different triangle only where both lie within rounding of one t: a shared edge or corner.
    diff = np.nonzero(precise.hit & ~same)[0]
    t_other = nk_oracle.t_of(s.V, s.T, O[diff], D[diff], fast.prim[diff])
    assert np.allclose(t_other, precise.t[diff], rtol=1e-5, atol=0)


def test_precise_t_is_the_default():
    assert sk.default_build_options()["precise_t"] is True
