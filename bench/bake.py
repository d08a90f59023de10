# SPDX-License-Identifier: GPL-3.0-or-later
"""End to end: light visibility baked into a 100k-vertex color attribute.

Cycles: bpy.ops.object.bake(type='SHADOW', target='VERTEX_COLORS'), one sample (a point light
of radius 0 casts a hard shadow, so one sample is already exact). Sightline: the add-on's
bpy.ops.sightline.bake_light_visibility from the built extension zip, installed into a
throwaway profile (so this runs in its own process: Blender reads the profile location once
at start-up), with 1 sample and with its default 16; and the same work done directly through
the library, for the split between the add-on and the core.

    python -m bench.bake [--side 317] [--zip dist/sightline-...zip] [--json]
"""
import argparse
import glob
import json
import os
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def make_scene(side):
    import bpy
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=side - 1, y_subdivisions=side - 1, size=10.0)
    grid = bpy.context.active_object
    bpy.ops.mesh.primitive_monkey_add(size=3.0, location=(0, 0, 2.0))
    monkey = bpy.context.active_object
    mod = monkey.modifiers.new("s", "SUBSURF")
    mod.levels = mod.render_levels = 2
    light_data = bpy.data.lights.new("point", "POINT")
    light_data.shadow_soft_size = 0.0
    light = bpy.data.objects.new("point", light_data)
    light.location = (2.0, -1.5, 8.0)
    scene.collection.objects.link(light)
    grid.data.color_attributes.new("visibility", "FLOAT_COLOR", "POINT")
    grid.data.color_attributes.active_color = grid.data.color_attributes["visibility"]
    return scene, grid, light


def cycles_bake(scene, grid, bake_type="SHADOW"):
    """Cycles' bake of `bake_type` into the grid's active color attribute, 1 sample on the CPU;
    returns its seconds."""
    import bpy
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1
    bpy.ops.object.select_all(action="DESELECT")
    grid.select_set(True)
    bpy.context.view_layer.objects.active = grid
    t0 = time.perf_counter()
    bpy.ops.object.bake(type=bake_type, target="VERTEX_COLORS")
    return time.perf_counter() - t0


def library_bake(grid, light):
    """What the operator does, through sightline_kd: export, build, one shadow ray per vertex."""
    import bpy
    import sightline_kd as sk
    from .rays import _offset_rtg
    t0 = time.perf_counter()
    dg = bpy.context.evaluated_depsgraph_get()
    Vs, Ts, base = [], [], 0
    for inst in dg.object_instances:
        ob = inst.object
        if ob.type != "MESH":
            continue
        m = ob.evaluated_get(dg).data
        m.calc_loop_triangles()
        v = np.empty(len(m.vertices) * 3, np.float32)
        m.attributes["position"].data.foreach_get("vector", v)
        v = v.reshape(-1, 3)
        M = np.array(inst.matrix_world)
        v = (v @ M[:3, :3].T + M[:3, 3]).astype(np.float32)
        t = np.empty(len(m.loop_triangles) * 3, np.int32)
        m.loop_triangles.foreach_get("vertices", t)
        Vs.append(v)
        Ts.append(t.reshape(-1, 3) + base)
        base += len(v)
    mesh = grid.data
    P = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.attributes["position"].data.foreach_get("vector", P)
    P = P.reshape(-1, 3) @ np.array(grid.matrix_world)[:3, :3].T + np.array(grid.matrix_world)[:3, 3]
    N = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertex_normals.foreach_get("vector", N)
    N = N.reshape(-1, 3)
    L = np.array(light.matrix_world.translation, np.float64)
    side = np.sign(np.einsum("ij,ij->i", L - P, N))[:, None]
    O = _offset_rtg(P.astype(np.float64), N * np.where(side == 0, 1, side))
    D = (L.astype(np.float32) - O).astype(np.float32)
    ends = O.astype(np.float64) + D.astype(np.float64)
    box = (np.minimum(O.min(0), ends.min(0)), np.maximum(O.max(0), ends.max(0)))  # holds every segment
    # As the operator: a tree for this many rays, without what none of them can reach
    tree = sk.KDTree(np.concatenate(Vs), np.concatenate(Ts), expected_rays=len(O), ray_box=box)
    lit = ~tree.occluded(O, D, tmax=1.0)
    rgba = np.ones((len(P), 4), np.float32)
    rgba[:, :3] = lit[:, None]
    mesh.color_attributes["visibility"].data.foreach_set("color", rgba.ravel())
    return time.perf_counter() - t0, int(lit.sum())


def install(zip_path):
    import bpy
    result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default",
                                                      enable_on_install=True)
    return result == {"FINISHED"}


def operator_available():
    import bpy
    return hasattr(bpy.ops, "sightline") and "bake_light_visibility" in dir(bpy.ops.sightline)


def operator_bake(grid, samples):
    import bpy
    bpy.ops.object.select_all(action="DESELECT")
    grid.select_set(True)
    bpy.context.view_layer.objects.active = grid
    t0 = time.perf_counter()
    result = bpy.ops.sightline.bake_light_visibility(samples=samples, attribute="LightVisibility")
    seconds = time.perf_counter() - t0
    if result != {"FINISHED"}:
        raise RuntimeError(f"bake_light_visibility returned {result}")
    n = len(grid.data.vertices)
    values = np.empty(n * 4, np.float32)
    grid.data.color_attributes["LightVisibility"].data.foreach_get("color", values)
    return seconds, values.reshape(-1, 4)[:, 0]


def default_zip():
    zips = sorted(glob.glob(os.path.join(ROOT, "dist", "sightline-*-linux_x64.zip")))
    return zips[-1] if zips else None


def run(side=317, zip_path=None):
    import bpy  # noqa: F401
    out = {}
    out["installed"] = bool(zip_path) and install(zip_path)
    scene, grid, light = make_scene(side)
    verts = len(grid.data.vertices)
    out["vertices"] = verts
    out["cycles_s"] = cycles_bake(scene, grid)
    cyc = np.empty(verts * 4, np.float32)
    grid.data.color_attributes["visibility"].data.foreach_get("color", cyc)
    out["library_s"], out["library_lit"] = library_bake(grid, light)
    lib = np.empty(verts * 4, np.float32)
    grid.data.color_attributes["visibility"].data.foreach_get("color", lib)
    # Cycles' shadow pass is 1 where lit; count the vertices on which the two disagree
    out["disagree"] = int(np.count_nonzero((cyc.reshape(-1, 4)[:, 0] > 0.5) != (lib.reshape(-1, 4)[:, 0] > 0.5)))
    out["operator"] = operator_available()
    if out["operator"]:
        lib_lit = lib.reshape(-1, 4)[:, 0] > 0.5
        for samples in (1, 16):
            seconds, values = operator_bake(grid, samples)
            out[f"operator_{samples}_s"] = seconds
            out[f"operator_{samples}_disagree_library"] = int(np.count_nonzero((values > 0.5) != lib_lit))
    return out


def run_isolated(side=317, zip_path=None, timeout=900):
    """run() in a child process with a throwaway Blender profile; returns its result dict."""
    import shutil
    import subprocess
    import sys
    zip_path = zip_path or default_zip()
    profile = tempfile.mkdtemp(prefix="sightline-bench-profile-")
    env = dict(os.environ, BLENDER_USER_RESOURCES=profile)
    cmd = [sys.executable, "-m", "bench.bake", "--side", str(side), "--json"] + (["--zip", zip_path] if zip_path else [])
    try:
        done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("{")]
    if done.returncode != 0 or not lines:
        raise RuntimeError(f"bench.bake failed ({done.returncode}): {done.stderr[-2000:]}")
    return json.loads(lines[-1])


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--side", type=int, default=317, help="grid vertices per side (317^2 = 100,489)")
    ap.add_argument("--zip", help="the extension zip to install (default: the newest in dist/)")
    ap.add_argument("--json", action="store_true", help="print one JSON line (used by bench.run)")
    a = ap.parse_args()
    if "BLENDER_USER_RESOURCES" not in os.environ:
        os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="sightline-bench-profile-")
    result = run(a.side, a.zip or default_zip())
    print(json.dumps(result) if a.json else result)
