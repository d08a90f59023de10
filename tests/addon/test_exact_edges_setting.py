# SPDX-License-Identifier: GPL-3.0-or-later
"""Exact edges from the add-on: the panel's setting, each operator's own property and the CLI's
--exact-edges reach the tree (its summary and the compare report say what the tree was built
with), and on a scene where the float edge test is right the answers do not change.

Whether exact edges are right where the float test is not is the native tests' question
(tests/native/test_exact_edges.py, against exact arithmetic)."""
import importlib
import json
import os
import sys

import bpy
import numpy as np
import pytest

import addon_scenes as scenes
from addon_env import MODULE, ROOT

sys.path.insert(0, os.path.join(ROOT, "demo"))
import panel_image  # noqa: E402

NOTE = "exact edges"


@pytest.fixture
def scene(empty_scene):
    g = scenes.grid(n=21)
    scenes.box()
    scenes.point_light(radius=0.2)
    scenes.camera()
    r = empty_scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = 40, 30, 100
    scenes.select_only(g)
    return g


def summary():
    return bpy.context.scene.sightline.last_summary


@pytest.mark.parametrize("bake, attribute, extra", [
    ("bake_light_visibility", "LightVisibility", {"samples": 4}),
    ("bake_camera_visibility", "CameraVisibility", {}),
])
def test_a_bake_with_exact_edges_says_so_and_bakes_the_same_values(scene, bake, attribute, extra):
    operator = getattr(bpy.ops.sightline, bake)
    assert operator(attribute="Float", **extra) == {"FINISHED"}
    assert NOTE not in summary()
    assert operator(attribute="Exact", exact_edges=True, **extra) == {"FINISHED"}
    assert NOTE in summary()
    exact = scenes.color_values(scene, "Exact")
    assert 0 < exact[:, 0].mean() < 1  # lit and shadowed vertices both
    np.testing.assert_array_equal(exact, scenes.color_values(scene, "Float"))


def test_the_scene_setting_reaches_the_tree_and_the_operators_property_wins(scene):
    settings = bpy.context.scene.sightline
    settings.exact_edges = True
    assert bpy.ops.sightline.bake_camera_visibility() == {"FINISHED"}
    assert NOTE in summary()
    assert bpy.ops.sightline.bake_camera_visibility(exact_edges=False) == {"FINISHED"}
    assert NOTE not in summary()


def test_cast_camera_rays_with_exact_edges_gives_the_same_image(scene, tmp_path):
    arrays = {}
    for exact in (False, True):
        path = str(tmp_path / f"cast-{exact}.npz")
        assert bpy.ops.sightline.cast_camera_rays(image_path=path, exact_edges=exact) == {"FINISHED"}
        assert (NOTE in summary()) == exact
        arrays[exact] = np.load(path)
    assert 0 < (arrays[True]["object"] >= 0).mean() < 1
    for key in ("depth", "object"):
        np.testing.assert_array_equal(arrays[True][key], arrays[False][key])


def test_the_compare_report_says_which_edge_test_the_tree_used(scene, tmp_path):
    reports = {}
    for exact in (False, True):
        path = str(tmp_path / f"compare-{exact}.json")
        assert bpy.ops.sightline.compare_with_embree(report_path=path, repeats=1, samples=1,
                                                     exact_edges=exact) == {"FINISHED"}
        assert ("sightline with exact edges" in summary()) == exact
        reports[exact] = json.load(open(path))
    assert reports[False]["exact_edges"] is False and reports[True]["exact_edges"] is True
    assert reports[True]["rays"] == reports[False]["rays"] > 0
    assert reports[True]["disagreements"] == reports[False]["disagreements"]


def test_the_panel_shows_the_setting(scene):
    checks = [payload for kind, _, payload in panel_image.record(bpy.context) if kind == "check"]
    assert checks == [("Exact Edges", False)]
    bpy.context.scene.sightline.exact_edges = True
    checks = [payload for kind, _, payload in panel_image.record(bpy.context) if kind == "check"]
    assert checks == [("Exact Edges", True)]


def test_the_cli_flag_reaches_the_tree(ext, scene, tmp_path, capsys):
    cli = importlib.import_module(MODULE + ".addon.cli")
    path = str(tmp_path / "scene.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    out = str(tmp_path / "baked.blend")
    assert cli.main(["bake", path, "-o", out, "--samples", "2", "--light", "--exact-edges"]) == 0
    assert NOTE in capsys.readouterr().out
    assert cli.main(["bake", path, "-o", out, "--samples", "2", "--light"]) == 0
    assert NOTE not in capsys.readouterr().out
    report = str(tmp_path / "r.json")
    assert cli.main(["compare", path, "--report", report, "--repeats", "1", "--samples", "1", "--exact-edges"]) == 0
    assert json.load(open(report))["exact_edges"] is True
