# SPDX-License-Identifier: GPL-3.0-or-later
"""End to end: light visibility baked into a 100k-vertex color attribute.

Cycles: bpy.ops.object.bake(type='SHADOW', target='VERTEX_COLORS'), one sample (a point light
of radius 0 casts a hard shadow, so one sample is already exact). Sightline: the add-on's
bpy.ops.sightline.bake_light_visibility when it is registered; until then the same work done
through the library (read the mesh, build, shadow rays from every vertex, write the
attribute), labelled as such.

    python -m bench.bake [--side 317]
"""
import argparse
import os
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


def cycles_bake(scene, grid):
    import bpy
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1
    bpy.ops.object.select_all(action="DESELECT")
    grid.select_set(True)
    bpy.context.view_layer.objects.active = grid
    t0 = time.perf_counter()
    bpy.ops.object.bake(type="SHADOW", target="VERTEX_COLORS")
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
    tree = sk.KDTree(np.concatenate(Vs), np.concatenate(Ts))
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
    lit = ~tree.occluded(O, D, tmax=1.0)
    rgba = np.ones((len(P), 4), np.float32)
    rgba[:, :3] = lit[:, None]
    mesh.color_attributes["visibility"].data.foreach_set("color", rgba.ravel())
    return time.perf_counter() - t0, int(lit.sum())


def operator_available():
    import bpy
    return hasattr(bpy.ops, "sightline") and "bake_light_visibility" in dir(bpy.ops.sightline)


def run(side=317):
    import bpy  # noqa: F401
    scene, grid, light = make_scene(side)
    verts = len(grid.data.vertices)
    out = dict(vertices=verts)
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
        t0 = time.perf_counter()
        bpy.ops.sightline.bake_light_visibility()
        out["operator_s"] = time.perf_counter() - t0
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--side", type=int, default=317, help="grid vertices per side (317^2 = 100,489)")
    print(run(ap.parse_args().side))
