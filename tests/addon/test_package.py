# SPDX-License-Identifier: GPL-3.0-or-later
"""The built zip: exactly the files that ship, accepted by blender_ext.py, and self-contained."""
import os
import subprocess
import sys
import zipfile

import bpy

from addon_env import PROFILE


def blender_ext():
    path = os.path.join(bpy.utils.system_resource("SCRIPTS"), "addons_core", "bl_pkg", "cli", "blender_ext.py")
    assert os.path.isfile(path), f"blender_ext.py not found inside the bpy module at {path}"
    return path


def test_zip_holds_exactly_the_addon_wrapper_and_library(zip_path):
    names = zipfile.ZipFile(zip_path).namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names
    assert "sightline_kd/lib/libsightline_kd.so" in names
    assert "sightline_kd/__init__.py" in names and "addon/__init__.py" in names
    for name in names:
        top = name.split("/")[0]
        assert top in ("blender_manifest.toml", "__init__.py", "addon", "sightline_kd"), name
        assert "__pycache__" not in name and not name.endswith(".pyc"), name
        assert name.endswith(".py") or name in ("blender_manifest.toml", "sightline_kd/lib/libsightline_kd.so"), name
    manifest = zipfile.ZipFile(zip_path).read("blender_manifest.toml").decode()
    assert 'platforms = ["linux-x64"]' in manifest  # written by --split-platforms


def test_blender_ext_validate_accepts_the_zip(zip_path):
    run = subprocess.run([sys.executable, blender_ext(), "validate", zip_path], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "Success" in run.stdout


def test_installed_addon_uses_its_bundled_wrapper(ext):
    engine = __import__(ext.__name__ + ".addon.engine", fromlist=["kd"])
    kd = engine.kd()
    assert kd.__name__ == ext.__name__ + ".sightline_kd"
    assert os.path.realpath(kd.__file__).startswith(os.path.realpath(PROFILE))
    assert os.path.realpath(kd.library_path()).startswith(os.path.realpath(PROFILE))


def test_operators_panel_and_settings_are_registered(ext, empty_scene):
    for name in ("bake_light_visibility", "bake_camera_visibility", "cast_camera_rays", "compare_with_embree",
                 "show_attribute"):
        assert hasattr(bpy.ops.sightline, name), name
    assert bpy.types.Panel.bl_rna_get_subclass_py("SIGHTLINE_PT_main").bl_category == "Sightline"
    assert empty_scene.sightline.light_attribute == "LightVisibility"
    for op in (bpy.types.SIGHTLINE_OT_bake_light_visibility, bpy.types.SIGHTLINE_OT_cast_camera_rays):
        assert {"REGISTER", "UNDO"} <= set(op.bl_options)


def test_poll_explains_itself(ext, empty_scene):
    import pytest
    cases = [(bpy.ops.sightline.bake_light_visibility, "Select one or more mesh objects"),
             (bpy.ops.sightline.bake_camera_visibility, "no active camera"),
             (bpy.ops.sightline.cast_camera_rays, "no active camera")]
    for op, message in cases:
        assert not op.poll()
        with pytest.raises(RuntimeError, match=message):
            op()
    empty_scene.sightline.running = True
    with pytest.raises(RuntimeError, match="job is running"):
        bpy.ops.sightline.compare_with_embree()
    empty_scene.sightline.running = False
