# SPDX-License-Identifier: GPL-3.0-or-later
"""`make extension` gives one zip per platform, each holding only its own native library.

The zips come from blender_ext.py's --split-platforms (mk/extension.mk); this checks that both
validate, that each declares only its own platform, and that the Windows zip ships exactly
the DLL that `make test-windows` ran under Wine. Skips until the zips are built, except under
`make test-windows` (SIGHTLINE_REQUIRE_WINDOWS=1), where a missing zip fails.
"""
import ast
import glob
import hashlib
import importlib.util
import os
import subprocess
import sys
import tomllib
import zipfile

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MANIFEST = os.path.join(ROOT, "blender_manifest.toml")
WINDOWS_DLL = os.environ.get("SIGHTLINE_WINDOWS_DLL", os.path.join(ROOT, "build", "windows", "sightline_kd.dll"))
LIBRARIES = {"linux-x64": "libsightline_kd.so", "windows-x64": "sightline_kd.dll"}


def _manifest():
    if not os.path.exists(MANIFEST):
        pytest.skip("no blender_manifest.toml yet")
    with open(MANIFEST, "rb") as f:
        return tomllib.load(f)


def _zip(platform):
    manifest = _manifest()
    path = os.path.join(ROOT, "dist", f"{manifest['id']}-{manifest['version']}-{platform.replace('-', '_')}.zip")
    if not os.path.exists(path):
        message = f"{path} not built (run `make extension`)"
        if os.environ.get("SIGHTLINE_REQUIRE_WINDOWS") == "1":
            pytest.fail(message)
        pytest.skip(message)
    return path


def _blender_ext():
    spec = importlib.util.find_spec("bpy")
    assert spec is not None and spec.submodule_search_locations, "the bpy module is not installed"
    found = []
    for folder in spec.submodule_search_locations:
        found += glob.glob(os.path.join(folder, "*", "scripts", "addons_core", "bl_pkg", "cli", "blender_ext.py"))
    assert found, "blender_ext.py not found inside the bpy module"
    return found[0]


def test_manifest_lists_both_platforms():
    assert set(_manifest()["platforms"]) == set(LIBRARIES)


@pytest.mark.parametrize("platform", sorted(LIBRARIES))
def test_zip_validates(platform):
    path = _zip(platform)
    run = subprocess.run([sys.executable, _blender_ext(), "validate", path], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


@pytest.mark.parametrize("platform", sorted(LIBRARIES))
def test_zip_holds_only_its_own_library(platform):
    with zipfile.ZipFile(_zip(platform)) as z:
        names = z.namelist()
        manifest = tomllib.loads(z.read("blender_manifest.toml").decode())
    libraries = [n for n in names if os.path.basename(n) in LIBRARIES.values() or n.endswith((".so", ".dll", ".dylib"))]
    assert libraries == [f"sightline_kd/lib/{LIBRARIES[platform]}"], libraries
    # --split-platforms narrows the zip's manifest to the one platform in [build.generated],
    # which Blender reads in place of the top-level list.
    assert manifest["build"]["generated"]["platforms"] == [platform]


@pytest.mark.parametrize("platform", sorted(LIBRARIES))
def test_zip_wrapper_looks_for_the_library_it_ships(platform):
    with zipfile.ZipFile(_zip(platform)) as z:
        source = z.read("sightline_kd/_abi.py").decode()
    names = next(ast.literal_eval(node.value) for node in ast.walk(ast.parse(source))
                 if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "LIBRARY_NAMES" for t in node.targets))
    assert names[platform] == LIBRARIES[platform]


INSTALL_SCRIPT = """
import os, sys, bpy
repo = bpy.context.preferences.extensions.repos.new(
    name="trial", module="trial", custom_directory=sys.argv[2], source="USER")
bpy.ops.extensions.package_install_files(filepath=sys.argv[1], repo="trial", enable_on_install=False)
print("INSTALLED:", sorted(n for n in os.listdir(sys.argv[2]) if not n.startswith(".")))
"""


def test_windows_zip_is_refused_on_linux(tmp_path):
    # Blender's own platform gate, from the zip's manifest: a user who picks the wrong zip is told.
    path = _zip("windows-x64")
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "profile"))
    run = subprocess.run([sys.executable, "-c", INSTALL_SCRIPT, path, str(tmp_path / "repo")],
                         capture_output=True, text=True, env=env, timeout=300)
    out = run.stdout + run.stderr
    assert run.returncode == 0, out
    assert "INSTALLED: []" in out, out
    assert "isn't one of (windows-x64)" in out, out


def test_windows_zip_ships_the_dll_tested_under_wine():
    if not os.path.exists(WINDOWS_DLL):
        pytest.skip(f"{WINDOWS_DLL} not built")
    with zipfile.ZipFile(_zip("windows-x64")) as z:
        shipped = z.read("sightline_kd/lib/sightline_kd.dll")
    with open(WINDOWS_DLL, "rb") as f:
        built = f.read()
    assert hashlib.sha256(shipped).hexdigest() == hashlib.sha256(built).hexdigest()
