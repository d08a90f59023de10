# SPDX-License-Identifier: GPL-3.0-or-later
"""Small test scenes built with bpy.data (no operators), and their float64 oracles."""
import bpy
import numpy as np
from mathutils import Vector


def link(ob, collection=None):
    (collection or bpy.context.scene.collection).objects.link(ob)
    return ob


def grid(name="Grid", size=4.0, n=41, z=0.0):
    """n x n vertices over [-size/2, size/2]^2 at height z, quads."""
    xs = np.linspace(-size / 2, size / 2, n)
    verts = [(x, y, z) for y in xs for x in xs]
    faces = [(j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i)
             for j in range(n - 1) for i in range(n - 1)]
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    me.update()
    return link(bpy.data.objects.new(name, me))


def box(name="Box", lo=(-0.5, -0.5, 0.5), hi=(0.5, 0.5, 1.5)):
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    verts = [(x, y, z) for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)]
    faces = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    me.update()
    return link(bpy.data.objects.new(name, me))


def point_light(name="Light", location=(0.3, 0.2, 4.0), radius=0.0, kind="POINT"):
    data = bpy.data.lights.new(name, kind)
    if hasattr(data, "shadow_soft_size"):
        data.shadow_soft_size = radius
    ob = bpy.data.objects.new(name, data)
    ob.location = location
    return link(ob)


def camera(name="Camera", location=(4.0, -3.5, 3.0), target=(0.0, 0.0, 0.3), lens=35.0):
    data = bpy.data.cameras.new(name)
    data.lens = lens
    ob = bpy.data.objects.new(name, data)
    ob.location = location
    direction = Vector(target) - Vector(location)
    ob.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
    link(ob)
    bpy.context.scene.camera = ob
    bpy.context.view_layer.update()
    return ob


def select_only(*objects):
    for ob in bpy.context.view_layer.objects:
        ob.select_set(False)
    for ob in objects:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = objects[0] if objects else None


def segment_box(p, q, lo, hi):
    """float64 slab test: does the segment p->q (rows) meet the box [lo, hi]?"""
    p = np.asarray(p, np.float64)
    d = np.asarray(q, np.float64) - p
    t0 = np.zeros(len(p))
    t1 = np.ones(len(p))
    for k in range(3):
        with np.errstate(divide="ignore", invalid="ignore"):
            a = (lo[k] - p[:, k]) / d[:, k]
            b = (hi[k] - p[:, k]) / d[:, k]
        near = np.where(d[:, k] == 0, np.where((p[:, k] >= lo[k]) & (p[:, k] <= hi[k]), -np.inf, np.inf),
                        np.minimum(a, b))
        far = np.where(d[:, k] == 0, np.where((p[:, k] >= lo[k]) & (p[:, k] <= hi[k]), np.inf, -np.inf),
                       np.maximum(a, b))
        t0 = np.maximum(t0, near)
        t1 = np.minimum(t1, far)
    return t0 <= t1


def blocked_with_margin(p, q, lo, hi, margin):
    """(blocked, certain): blocked by the exact box; certain where the box grown and shrunk by
    `margin` give the same answer (so the segment is not near a box edge)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    exact = segment_box(p, q, lo, hi)
    grown = segment_box(p, q, lo - margin, hi + margin)
    shrunk = segment_box(p, q, lo + margin, hi - margin)
    return exact, grown == shrunk


def mesh_world_vertices(ob):
    me = ob.data
    co = np.empty(len(me.vertices) * 3)
    me.vertices.foreach_get("co", co)
    m = np.array(ob.matrix_world)
    return co.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3]


def color_values(ob, name):
    attr = ob.data.color_attributes[name]
    rgba = np.empty(len(attr.data) * 4, np.float32)
    attr.data.foreach_get("color", rgba)
    return rgba.reshape(-1, 4)
