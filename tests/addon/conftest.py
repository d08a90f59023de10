# SPDX-License-Identifier: GPL-3.0-or-later
"""The add-on tests run the real bpy module against the built extension zip, installed into a
throwaway user profile: what a user installs is what is tested."""
import glob
import importlib
import os
import shutil

import pytest

from addon_env import MODULE, PROFILE, REPO, ROOT

import bpy  # noqa: E402  (after addon_env has set BLENDER_USER_RESOURCES)


def built_zip():
    zips = sorted(glob.glob(os.path.join(ROOT, "dist", "sightline-*-linux_x64.zip")))
    if not zips:
        pytest.fail("no dist/sightline-*-linux_x64.zip: run `make extension` first (make test does)")
    return zips[-1]


@pytest.fixture(scope="session")
def zip_path():
    return built_zip()


@pytest.fixture(scope="session")
def ext(zip_path):
    """The installed and enabled extension's root module."""
    result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo=REPO, enable_on_install=True)
    assert result == {"FINISHED"}, result
    module = importlib.import_module(MODULE)
    yield module
    shutil.rmtree(PROFILE, ignore_errors=True)


@pytest.fixture
def empty_scene(ext):
    bpy.ops.wm.read_homefile(use_empty=True)
    assert hasattr(bpy.types.Scene, "sightline"), "the extension was disabled by the reset"
    return bpy.context.scene


@pytest.fixture
def core(ext):
    return importlib.import_module(MODULE + ".addon.core")
