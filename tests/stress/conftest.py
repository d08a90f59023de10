# SPDX-License-Identifier: GPL-3.0-or-later
"""Fixtures for the stress tests."""
import pytest

from stress_scenes import triangle_soup


@pytest.fixture(scope="module")
def soup_tree():
    import sightline_kd as sk
    vertices, triangles = triangle_soup(20_000)
    return sk.KDTree(vertices, triangles)
