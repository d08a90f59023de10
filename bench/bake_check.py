# SPDX-License-Identifier: GPL-3.0-or-later
"""Why Cycles' SHADOW bake and Sightline's light visibility disagree on the bake scene.

On the bench's bake scene (bench/bake.py: a grid under a subdivided monkey and a sizeless
point light) about 13 % of the vertices disagree when Cycles' SHADOW value is thresholded at
0.5. This checks both sides against an independent reference:
  - Sightline's per-vertex visibility against mathutils' BVHTree.ray_cast from each vertex
    (offset 1e-4 up) to the light, over the monkey's evaluated, world-space triangles;
  - Cycles' SHADOW bake into a per-corner attribute, against the same reference at each
    corner's vertex: what a fully shadowed corner reads, and whether the dark corners of lit
    vertices follow the shadow at a fixed distance in loop order;
  - Cycles' EMIT bake of the surface position into the same kind of attribute: whether the bake
    evaluates each corner where that corner is.

    python -m bench.bake_check [--side 101]
"""
import argparse
import sys

import numpy as np


def reference_visibility(scene, grid, light):
    """Per grid vertex: True where nothing lies between it (1e-4 up) and the light."""
    import bpy
    import mathutils
    from mathutils.bvhtree import BVHTree
    dg = bpy.context.evaluated_depsgraph_get()
    blockers = [o for o in scene.objects if o.type == "MESH" and o != grid]
    verts, tris = [], []
    for ob in blockers:
        mesh = ob.evaluated_get(dg).to_mesh()
        mesh.calc_loop_triangles()
        base = len(verts)
        verts += [ob.matrix_world @ v.co for v in mesh.vertices]
        tris += [tuple(base + i for i in t.vertices) for t in mesh.loop_triangles]
    bvh = BVHTree.FromPolygons(verts, tris)
    target = mathutils.Vector(light.location)
    lit = np.zeros(len(grid.data.vertices), bool)
    for i, v in enumerate(grid.data.vertices):
        p = grid.matrix_world @ v.co + mathutils.Vector((0.0, 0.0, 1e-4))
        d = target - p
        lit[i] = bvh.ray_cast(p, d.normalized(), d.length)[0] is None
    return lit


def corner_bake(scene, grid, bake_type, name):
    """Cycles' bake of `bake_type` (bench.bake's settings) into a new per-corner color
    attribute: (loops, 3)."""
    from . import bake
    attr = grid.data.color_attributes.new(name, "FLOAT_COLOR", "CORNER")
    grid.data.color_attributes.active_color = attr
    bake.cycles_bake(scene, grid, bake_type)
    values = np.empty(len(grid.data.loops) * 4, np.float32)
    grid.data.color_attributes[name].data.foreach_get("color", values)
    return values.reshape(-1, 4)[:, :3]


def position_material(grid):
    """An emission shader whose color is the surface position, for the EMIT bake."""
    import bpy
    mat = bpy.data.materials.new("bake_check_position")
    if mat.node_tree is None:  # Blender before 5.0 (use_nodes is deprecated there on)
        mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    geometry = nodes.new("ShaderNodeNewGeometry")
    emission = nodes.new("ShaderNodeEmission")
    output = nodes.new("ShaderNodeOutputMaterial")
    links.new(geometry.outputs["Position"], emission.inputs["Color"])
    links.new(emission.outputs["Emission"], output.inputs["Surface"])
    grid.data.materials.append(mat)


def run(side):
    import bpy
    from . import bake
    scene, grid, light = bake.make_scene(side)
    n = len(grid.data.vertices)
    bake.library_bake(grid, light)
    ours = np.empty(n * 4, np.float32)
    grid.data.color_attributes["visibility"].data.foreach_get("color", ours)
    ours = ours.reshape(-1, 4)[:, 0] > 0.5
    ref = reference_visibility(scene, grid, light)
    out = dict(vertices=n, ours_lit=int(ours.sum()), reference_lit=int(ref.sum()),
               ours_vs_reference=int(np.count_nonzero(ours != ref)), blender=bpy.app.version_string)

    loop_vertex = np.empty(len(grid.data.loops), np.int32)
    grid.data.loops.foreach_get("vertex_index", loop_vertex)
    shadow = corner_bake(scene, grid, "SHADOW", "bake_check_shadow")[:, 0]
    lit_corner = ref[loop_vertex]
    out["corners"] = len(loop_vertex)
    out["cycles_shadowed_corner_median"] = float(np.median(shadow[~lit_corner]))
    out["cycles_lit_corner_median"] = float(np.median(shadow[lit_corner]))
    out["corners_disagree_at_0.5"] = int(np.count_nonzero((shadow > 0.5) != lit_corner))
    # Dark corners of lit vertices: do they follow the shadowed corners at one distance in
    # loop order? The best such distance, and how many of them it explains.
    dark_lit = (shadow < 0.75) & lit_corner
    row = 8 * (side - 1)  # two rows of quads' corners in loop order: far enough to find it
    overlap = [(int(np.count_nonzero(np.roll(~lit_corner, k) & dark_lit)), k) for k in range(1, row)]
    best, shift = max(overlap)
    near = np.roll(~lit_corner, shift) | np.roll(~lit_corner, -shift)
    out["dark_corners_of_lit_vertices"] = int(dark_lit.sum())
    out["best_loop_shift"] = shift
    out["explained_by_that_shift"] = int(np.count_nonzero(dark_lit & near))

    position_material(grid)
    position = corner_bake(scene, grid, "EMIT", "bake_check_position")
    P = np.array([grid.matrix_world @ v.co for v in grid.data.vertices])
    miss = np.linalg.norm(position[:, :2] - P[loop_vertex, :2], axis=1)
    out["emit_position_error_max"] = float(miss.max())
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--side", type=int, default=101, help="grid vertices per side (bench.bake uses 317)")
    r = run(ap.parse_args(argv).side)
    print(f"Blender {r['blender']}, {r['vertices']} vertices, {r['corners']} corners")
    print(f"Sightline lit {r['ours_lit']}, mathutils reference lit {r['reference_lit']}: "
          f"{r['ours_vs_reference']} vertices disagree")
    print(f"Cycles SHADOW, per corner: median {r['cycles_shadowed_corner_median']:.3f} where the reference is "
          f"shadowed, {r['cycles_lit_corner_median']:.3f} where it is lit; {r['corners_disagree_at_0.5']} corners "
          "disagree at 0.5")
    print(f"dark corners (< 0.75) of lit vertices: {r['dark_corners_of_lit_vertices']}, of which "
          f"{r['explained_by_that_shift']} lie {r['best_loop_shift']} loops before or after a shadowed corner")
    print(f"Cycles EMIT of the position: at most {r['emit_position_error_max']:.4f} from each corner's vertex")
    return 0


if __name__ == "__main__":
    sys.exit(main())
