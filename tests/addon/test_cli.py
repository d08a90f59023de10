# SPDX-License-Identifier: GPL-3.0-or-later
"""`blender --command sightline ...`: the registered function, run through the bpy module."""
import importlib
import json

import bpy
import numpy as np
import pytest

import addon_scenes as scenes
from addon_env import MODULE


@pytest.fixture
def cli(ext):
    return importlib.import_module(MODULE + ".addon.cli")


@pytest.fixture
def scene_file(empty_scene, tmp_path):
    g = scenes.grid(n=21)
    scenes.box()
    scenes.point_light(radius=0.0)
    scenes.camera()
    r = empty_scene.render
    r.resolution_x, r.resolution_y = 40, 30
    scenes.select_only(g)
    path = str(tmp_path / "scene.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    return path


def test_command_is_registered_with_blender(cli):
    assert cli._handle is not None


@pytest.mark.parametrize("argv", [["--help"], ["bake", "--help"], ["compare", "--help"], ["cast", "--help"]])
def test_help(cli, capsys, argv):
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "usage: blender --command sightline" in out
    if argv[0] != "--help":
        assert argv[0] in out and "blend" in out


def test_bad_arguments_and_missing_file_fail(cli, tmp_path, capsys):
    assert cli.main([]) == 2
    assert cli.main(["frobnicate"]) == 2
    assert cli.main(["bake", str(tmp_path / "missing.blend"), "-o", str(tmp_path / "o.blend")]) == 1
    assert "no such .blend file" in capsys.readouterr().err


def test_bake_saves_both_attributes(cli, scene_file, tmp_path, capsys):
    out = str(tmp_path / "out" / "baked.blend")
    assert cli.main(["bake", scene_file, "-o", out, "--samples", "2"]) == 0
    text = capsys.readouterr().out
    assert "Light visibility" in text and "Camera visibility" in text and "saved" in text
    bpy.ops.wm.open_mainfile(filepath=out)
    grid = bpy.data.objects["Grid"]
    light = scenes.color_values(grid, "LightVisibility")[:, 0]
    camera = scenes.color_values(grid, "CameraVisibility")[:, 0]
    assert light.min() == 0.0 and light.max() == 1.0
    assert camera.min() == 0.0 and camera.max() == 1.0
    # the box is baked too (every mesh by default)
    assert "LightVisibility" in bpy.data.objects["Box"].data.color_attributes


def test_bake_unknown_object_fails(cli, scene_file, tmp_path, capsys):
    assert cli.main(["bake", scene_file, "-o", str(tmp_path / "x.blend"), "--objects", "Nope"]) == 1
    assert "Nope" in capsys.readouterr().err


def test_cast_writes_arrays(cli, scene_file, tmp_path):
    out = str(tmp_path / "cast.npz")
    assert cli.main(["cast", scene_file, "-o", out]) == 0
    data = np.load(out)
    assert data["depth"].shape == (30, 40) and data["object"].shape == (30, 40)
    hit = data["object"] >= 0
    assert 0 < hit.mean() < 1
    assert np.all(np.isfinite(data["depth"][hit])) and np.all(np.isinf(data["depth"][~hit]))
    assert set(data["objects"]) == {"Grid", "Box"}


def test_cast_rejects_unknown_image_type(cli, scene_file, tmp_path):
    assert cli.main(["cast", scene_file, "-o", str(tmp_path / "x.jpg")]) == 1


def test_compare_report_and_threshold(cli, scene_file, tmp_path):
    report = str(tmp_path / "r.json")
    assert cli.main(["compare", scene_file, "--report", report, "--repeats", "1", "--samples", "1"]) == 0
    data = json.load(open(report))
    for key in ("rays", "disagreements", "sightline_mrays_per_s", "embreex_mrays_per_s", "seconds"):
        assert key in data
    assert data["rays"] == 40 * 30 + data["shadow_rays"] and data["shadow_rays"] > 0
    assert data["disagreements"] <= 1e-4 * data["rays"]
    # a threshold below any possible value (negative) must fail
    assert cli.main(["compare", scene_file, "--report", report, "--repeats", "1", "--samples", "1",
                     "--max-disagreement", "-1"]) == 1


def test_python_expr_on_an_opened_file(ext, scene_file):
    """What `blender --background scene.blend --python-expr "..."` runs: the file's own
    selection and the scene's settings."""
    bpy.ops.wm.open_mainfile(filepath=scene_file)
    exec("import bpy; bpy.ops.sightline.bake_light_visibility()")
    values = scenes.color_values(bpy.data.objects["Grid"], "LightVisibility")[:, 0]
    assert values.min() == 0.0 and values.max() == 1.0
    assert "LightVisibility" not in bpy.data.objects["Box"].data.color_attributes  # not selected
