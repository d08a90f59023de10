# SPDX-License-Identifier: GPL-3.0-or-later
"""The demo scene, built with bpy: a floor, Suzanne, columns, an arch, instanced crates, three
kinds of light and a camera. Everything deterministic."""
import math

import bpy
from mathutils import Vector


def _mesh_object(name, op, **kwargs):
    op(**kwargs)
    ob = bpy.context.active_object
    ob.name = name
    ob.data.name = name
    return ob


def _apply_modifiers(ob):
    bpy.ops.object.select_all(action="DESELECT")
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    for mod in list(ob.modifiers):
        bpy.ops.object.modifier_apply(modifier=mod.name)


def build():
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    add = bpy.ops.mesh
    floor = _mesh_object("Floor", add.primitive_grid_add, x_subdivisions=160, y_subdivisions=160, size=14)
    monkey = _mesh_object("Suzanne", add.primitive_monkey_add, location=(0, 0, 1.1), rotation=(-0.35, 0, 0.5))
    sub = monkey.modifiers.new("Subdivision", "SUBSURF")
    sub.levels = 2
    _apply_modifiers(monkey)
    bpy.ops.object.shade_smooth()
    for i, (x, y) in enumerate([(-3, -1.5), (-3, 1.5), (3, -1.5), (3, 1.5)]):
        _mesh_object(f"Column{i}", add.primitive_cylinder_add, vertices=24, radius=0.3, depth=3.2,
                     location=(x, y, 1.6))
    arch = _mesh_object("Arch", add.primitive_torus_add, major_radius=1.8, minor_radius=0.18,
                        major_segments=64, minor_segments=12, location=(0, 2.6, 0), rotation=(math.pi / 2, 0, 0))
    arch.scale = (1.0, 1.0, 1.0)

    # Crates: one mesh in a collection that is not in the scene, placed by collection instances.
    crates = bpy.data.collections.new("Crates")
    _mesh_object("Crate", add.primitive_cube_add, size=0.6)
    crate = bpy.context.active_object
    for coll in list(crate.users_collection):
        coll.objects.unlink(crate)
    crates.objects.link(crate)
    for i in range(6):
        inst = bpy.data.objects.new(f"CrateInstance{i}", None)
        inst.instance_type = "COLLECTION"
        inst.instance_collection = crates
        angle = i * math.tau / 6 + 0.3
        inst.location = (4.6 * math.cos(angle), 4.6 * math.sin(angle), 0.3 + 0.6 * (i % 2))
        inst.rotation_euler = (0, 0, angle)
        scene.collection.objects.link(inst)

    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.data.angle = math.radians(3)
    sun.data.energy = 3.0
    sun.rotation_euler = (math.radians(40), math.radians(10), math.radians(35))
    scene.collection.objects.link(sun)
    area = bpy.data.objects.new("Area", bpy.data.lights.new("Area", "AREA"))
    area.data.shape = "RECTANGLE"
    area.data.size, area.data.size_y = 2.0, 1.0
    area.location = (-2.5, -3.0, 4.0)
    area.rotation_euler = (math.radians(35), 0, math.radians(-40))
    scene.collection.objects.link(area)
    point = bpy.data.objects.new("Point", bpy.data.lights.new("Point", "POINT"))
    point.data.shadow_soft_size = 0.25
    point.location = (2.0, -1.0, 3.5)
    scene.collection.objects.link(point)

    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.location = (7.5, -7.5, 5.2)
    cam.rotation_euler = (Vector((0, 0.3, 0.8)) - cam.location).to_track_quat("-Z", "Y").to_euler()
    cam.data.lens = 30
    scene.collection.objects.link(cam)
    scene.camera = cam
    top = bpy.data.objects.new("Overview", bpy.data.cameras.new("Overview"))
    top.location = (-6.0, 8.5, 11.0)
    top.rotation_euler = (Vector((0.5, -0.5, 0)) - top.location).to_track_quat("-Z", "Y").to_euler()
    top.data.lens = 24
    scene.collection.objects.link(top)
    scene.render.resolution_x, scene.render.resolution_y = 640, 360
    scene.render.resolution_percentage = 100

    bpy.ops.object.select_all(action="DESELECT")
    for ob in scene.objects:
        if ob.type == "MESH":
            ob.select_set(True)
    bpy.context.view_layer.objects.active = floor
    bpy.context.view_layer.update()
    return scene
