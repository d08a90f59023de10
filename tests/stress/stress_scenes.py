# SPDX-License-Identifier: GPL-3.0-or-later
"""Scenes for the stress tests: seeded, generated in code, small enough to stay fast."""
import os

import numpy as np

# `make check-native` runs these against the ASan+UBSan library (SIGHTLINE_SANITIZED=1):
# slower, and address-space limits do not work under ASan's shadow memory.
SANITIZED = os.environ.get("SIGHTLINE_SANITIZED") == "1"


def triangle_soup(count, seed=1, size=0.02):
    """`count` small random triangles in the unit cube (DESIGN.md's random soup)."""
    rng = np.random.default_rng(seed)
    centers = rng.random((count, 1, 3), dtype=np.float32)
    corners = centers + (rng.random((count, 3, 3), dtype=np.float32) - 0.5) * size
    vertices = corners.reshape(-1, 3).astype(np.float32)
    triangles = np.arange(3 * count, dtype=np.int32).reshape(-1, 3)
    return vertices, triangles


def random_rays(count, seed=2):
    """Rays from a sphere around the unit cube towards random points inside it."""
    rng = np.random.default_rng(seed)
    start = rng.normal(size=(count, 3))
    start = 0.5 + 1.5 * start / np.linalg.norm(start, axis=1, keepdims=True)
    target = rng.random((count, 3))
    return start.astype(np.float32), (target - start).astype(np.float32)
