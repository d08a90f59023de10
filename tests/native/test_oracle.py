# SPDX-License-Identifier: GPL-3.0-or-later
"""Agreement with a float64 brute-force oracle on small scenes, for both traversals:
exact hit/miss except within a tiny margin of an edge, t and prim (up to ties) as well."""
import numpy as np
import pytest

import nk_oracle
import nk_scenes
import sightline_kd as sk

SMALL = {
    "soup": lambda: nk_scenes.random_soup(200, seed=4, size=0.15),
    "sphere": lambda: nk_scenes.uv_sphere(8, 16),
    "torus": lambda: nk_scenes.torus(16, 8),
    "box_city": lambda: nk_scenes.boxes_mesh(nk_scenes.box_city_boxes(3, seed=2)),
}


@pytest.mark.parametrize("name", sorted(SMALL))
def test_random_rays_match_float64_oracle(name, algorithm):
    V, T = SMALL[name]()
    tree = sk.KDTree(V, T)
    O, D = nk_scenes.random_rays(6000, V.min(0), V.max(0), seed=21)
    hits = tree.intersect(O, D, algorithm=algorithm)
    assert hits.hit.sum() > 300
    ambiguous = nk_oracle.check_against_oracle(V, T, O, D, hits)
    assert ambiguous < 10


@pytest.mark.parametrize("name", sorted(SMALL))
def test_ray_bounds_match_float64_oracle(name, algorithm):
    """Per-ray tmin and tmax clip hits on both ends (t in [tmin, tmax])."""
    V, T = SMALL[name]()
    tree = sk.KDTree(V, T)
    O, D = nk_scenes.random_rays(4000, V.min(0), V.max(0), seed=22)
    rng = np.random.default_rng(23)
    tmin = (rng.random(len(O)) * 0.8).astype(np.float32)
    tmax = (tmin + rng.random(len(O)) * 0.8).astype(np.float32)
    hits = tree.intersect(O, D, tmin=tmin, tmax=tmax, algorithm=algorithm)
    nk_oracle.check_against_oracle(V, T, O, D, hits, tmin, tmax)
    occ = tree.occluded(O, D, tmin=tmin, tmax=tmax, algorithm=algorithm)
    assert np.array_equal(occ, hits.hit)


def test_barycentrics_follow_embree_convention():
    """u, v weight vertices 1 and 2: o + t d == (1-u-v) v0 + u v1 + v v2."""
    V, T = SMALL["soup"]()
    tree = sk.KDTree(V, T)
    O, D = nk_scenes.random_rays(4000, V.min(0), V.max(0), seed=24)
    h = tree.intersect(O, D)
    k = h.hit
    tri = V[T[h.prim[k]]].astype(np.float64)
    u, v = h.u[k, None].astype(np.float64), h.v[k, None].astype(np.float64)
    P = (1 - u - v) * tri[:, 0] + u * tri[:, 1] + v * tri[:, 2]
    Q = O[k].astype(np.float64) + h.t[k, None] * D[k].astype(np.float64)
    assert np.abs(P - Q).max() < 1e-4
    assert np.all((h.u[k] >= 0) & (h.v[k] >= 0) & (h.u[k] + h.v[k] <= 1 + 1e-6))
