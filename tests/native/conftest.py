# SPDX-License-Identifier: GPL-3.0-or-later
"""Fixtures for the native core tests: named scenes, their trees and embreex scenes, built once."""
import numpy as np
import pytest

import nk_oracle
import nk_scenes
import sightline_kd as sk

ALGORITHMS = ("ta_b", "ta_a")
FAR = np.array([1e4, -1e4, 5e3], np.float32)


def _far_sphere():
    V, T = nk_scenes.uv_sphere(32, 64)
    return (V + FAR).astype(np.float32), T


SCENES = {
    "soup": lambda: nk_scenes.random_soup(20000, seed=3, size=0.05),
    "sphere": lambda: nk_scenes.uv_sphere(48, 96),
    "torus": lambda: nk_scenes.torus(64, 32),
    "box_city": lambda: nk_scenes.boxes_mesh(nk_scenes.box_city_boxes(8)),
    "far_sphere": _far_sphere,
}


class Scene:
    """A named scene with its float32 geometry, kd-tree and embreex scene (made on demand)."""

    def __init__(self, name, V, T):
        self.name, self.V, self.T = name, V, T
        self.tree = sk.KDTree(V, T)
        self._embree = None
        self.diagonal = nk_scenes.diagonal(V)

    @property
    def embree(self):
        if self._embree is None:
            self._embree = nk_oracle.embree_scene(self.V, self.T)
        return self._embree


_cache = {}


def get_scene(name):
    if name not in _cache:
        V, T = SCENES[name]()
        _cache[name] = Scene(name, V, T)
    return _cache[name]


@pytest.fixture(params=sorted(SCENES))
def scene(request):
    return get_scene(request.param)


@pytest.fixture
def scene_by_name():
    return get_scene


@pytest.fixture(params=ALGORITHMS)
def algorithm(request):
    return request.param
