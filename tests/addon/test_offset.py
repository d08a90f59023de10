# SPDX-License-Identifier: GPL-3.0-or-later
"""Shadow-ray origin strategies on the hard cases (floor on a split plane, curved self-shadow,
grazing light at a crease; unit, tiny, huge and far-off scales) against a float64 oracle."""
import importlib

import pytest

import offset_cases
from addon_env import MODULE


@pytest.fixture(scope="module")
def table(ext):
    sk = importlib.import_module(MODULE + ".sightline_kd")
    offset = importlib.import_module(MODULE + ".addon.core.offset")
    return offset_cases.measure(sk, offset)


def test_every_case_has_receivers_to_judge(table):
    assert len(table) == 12
    for row in table.values():
        assert row["normal"][1] > 300


@pytest.mark.parametrize("method", ["normal", "skip"])
def test_default_and_skip_are_exact_at_every_scale(table, method):
    wrong = {case: row[method][0] for case, row in table.items() if row[method][0]}
    assert not wrong


def test_fixed_epsilon_breaks_on_tiny_scenes(table):
    """Why a fixed epsilon is not the default: 1e-4 world units skips real occluders in a
    scene of size 1e-5 (it is fine at unit scale)."""
    assert table[("floor under box", "unit")]["epsilon"][0] == 0
    assert table[("floor under box", "tiny (x1e-5)")]["epsilon"][0] > 0
    assert table[("sphere self-shadow", "tiny (x1e-5)")]["epsilon"][0] > 0
