# SPDX-License-Identifier: GPL-3.0-or-later
"""Benchmark scenes, all generated in code: Haines' SPD and four Blender-like scenes.

    from bench import scenes
    s = scenes.load("balls", 100_000)   # the parameters whose triangle count is nearest
    s.V, s.T, s.view

Generated meshes are cached as .npz under build/bench/scenes (they are deterministic).
"""
import math
import os
from dataclasses import dataclass

import numpy as np

from .interiors import INTERIORS
from .spd import SPD

REGISTRY = {**SPD, **INTERIORS}
SPD_NAMES = tuple(SPD)
NAMES = tuple(REGISTRY)
CACHE = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "build", "bench", "scenes")


@dataclass
class Scene:
    name: str
    params: tuple
    V: np.ndarray
    T: np.ndarray
    view: dict

    @property
    def label(self):
        return f"{self.name}-{_short(len(self.T))}"

    @property
    def extent(self):
        return float(np.max(self.V.max(0) - self.V.min(0)))


def _short(n):
    return f"{n / 1e6:.1f}M" if n >= 1e6 else f"{round(n / 1e3)}k"


def choose(name, target):
    """The candidate parameters whose formula count is nearest to target (in log scale)."""
    if name not in REGISTRY:
        raise ValueError(f"unknown scene {name!r}; known: {', '.join(NAMES)}")
    _, count, candidates = REGISTRY[name]
    return min(candidates, key=lambda p: abs(math.log(count(*p) / target)))


def load(name, target, cache=True):
    params = choose(name, target)
    path = os.path.join(CACHE, f"{name}-{'-'.join(map(str, params))}.npz")
    if cache and os.path.exists(path):
        z = np.load(path, allow_pickle=False)
        view = {k[5:]: z[k] for k in z.files if k.startswith("view_")}
        view["fov"] = float(view["fov"])
        return Scene(name, params, z["V"], z["T"], view)
    V, T, view = REGISTRY[name][0](*params)
    if cache:
        os.makedirs(CACHE, exist_ok=True)
        np.savez(path + ".tmp.npz", V=V, T=T, **{f"view_{k}": np.asarray(v) for k, v in view.items()})
        os.replace(path + ".tmp.npz", path)
    return Scene(name, params, V, T, view)
