# SPDX-License-Identifier: GPL-3.0-or-later
"""Scene export: only what a query can hit, instances with their matrices, reasons for skips."""
import importlib

import bpy
import numpy as np
import pytest

import addon_scenes as scenes
from addon_env import MODULE


@pytest.fixture
def export(ext):
    return importlib.import_module(MODULE + ".addon.export")


def test_arrays_and_object_index(export, empty_scene):
    g = scenes.grid(n=3)
    b = scenes.box()
    geo = export.export_scene(bpy.context, "shadow")
    assert geo.vertices.dtype == np.float32 and geo.triangles.dtype == np.int32
    assert geo.triangle_object.dtype == np.int32
    assert geo.vertices.shape == (9 + 8, 3) and geo.triangles.shape == (8 + 12, 3)
    names = [geo.objects[i] for i in geo.triangle_object]
    assert names.count("Grid") == 8 and names.count("Box") == 12
    b.location = (10, 0, 0)
    bpy.context.view_layer.update()
    geo = export.export_scene(bpy.context, "shadow")
    box_v = geo.vertices[geo.triangles[geo.triangle_object == geo.objects.index("Box")].ravel()]
    assert box_v[:, 0].min() == pytest.approx(9.5)  # world space
    assert geo.vertex_base == {"Grid": 0, "Box": 9}


def test_skips_are_counted_with_reasons(export, empty_scene):
    scenes.grid(n=3)
    hidden = scenes.box("Hidden")
    hidden.hide_render = True
    no_shadow = scenes.box("NoShadow")
    no_shadow.visible_shadow = False
    no_camera = scenes.box("NoCamera")
    no_camera.visible_camera = False
    geo = export.export_scene(bpy.context, "shadow")
    assert sorted(geo.objects) == ["Grid", "NoCamera"]
    assert geo.skipped == {"hidden for render": 1, "visible_shadow off": 1}
    geo = export.export_scene(bpy.context, "camera")
    assert sorted(geo.objects) == ["Grid", "NoShadow"]
    assert geo.skipped == {"hidden for render": 1, "visible_camera off": 1}
    assert "2 objects" in geo.summary() and "visible_camera off" in geo.summary()


def test_excluded_view_layer_collection(export, empty_scene):
    scenes.grid(n=3)
    coll = bpy.data.collections.new("Excluded")
    bpy.context.scene.collection.children.link(coll)
    scenes.box("InExcluded", ).users_collection[0].objects.unlink(bpy.data.objects["InExcluded"])
    coll.objects.link(bpy.data.objects["InExcluded"])
    bpy.context.view_layer.layer_collection.children["Excluded"].exclude = True
    geo = export.export_scene(bpy.context, "shadow")
    assert geo.objects == ["Grid"]


def test_frustum_culling_for_camera_queries(export, empty_scene):
    scenes.grid(n=3)
    behind = scenes.box("Behind", lo=(20, -20, 10), hi=(21, -19, 11))  # behind the camera
    cam = scenes.camera(location=(4.0, -3.5, 3.0), target=(0, 0, 0))
    params = export.camera_params(bpy.context.scene, cam)
    geo = export.export_scene(bpy.context, "camera", params, np.array(cam.matrix_world))
    assert geo.objects == ["Grid"] and geo.skipped == {"outside the camera frustum": 1}
    geo = export.export_scene(bpy.context, "shadow")  # shadow queries keep everything
    assert "Behind" in geo.objects and behind.name == "Behind"


def test_curves_and_text_export_through_to_mesh(export, empty_scene):
    curve = bpy.data.curves.new("Curve", "CURVE")
    curve.dimensions = "3D"
    spline = curve.splines.new("POLY")
    spline.points.add(2)
    for p, co in zip(spline.points, [(0, 0, 0, 1), (1, 0, 0, 1), (1, 1, 0, 1)]):
        p.co = co
    curve.bevel_depth = 0.1
    scenes.link(bpy.data.objects.new("Curve", curve))
    text = bpy.data.curves.new("Text", "FONT")
    text.body = "Hi"
    scenes.link(bpy.data.objects.new("Text", text))
    flat = bpy.data.curves.new("Flat", "CURVE")  # no bevel, no fill: no faces to hit
    flat.splines.new("POLY").points.add(1)
    scenes.link(bpy.data.objects.new("Flat", flat))
    geo = export.export_scene(bpy.context, "shadow")
    assert sorted(geo.objects) == ["Curve", "Text"]
    assert geo.skipped.get("no faces") == 1
    per = {n: int(np.count_nonzero(geo.triangle_object == i)) for i, n in enumerate(geo.objects)}
    assert per["Curve"] > 10 and per["Text"] > 10


def test_metaballs_export_through_to_mesh(export, empty_scene):
    mb = bpy.data.metaballs.new("Blob")
    mb.elements.new().radius = 1.0
    mb.resolution = 0.2
    scenes.link(bpy.data.objects.new("Blob", mb))
    bpy.context.view_layer.update()
    geo = export.export_scene(bpy.context, "shadow")
    assert geo.objects == ["Blob"] and geo.triangle_count > 50
    assert np.abs(geo.vertices).max() < 1.5


def _instance_on_points(target, instanced):
    group = bpy.data.node_groups.new("Scatter", "GeometryNodeTree")
    group.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    group.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, links = group.nodes, group.links
    gin, gout = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    info = nodes.new("GeometryNodeObjectInfo")
    info.inputs[0].default_value = instanced
    inst = nodes.new("GeometryNodeInstanceOnPoints")
    links.new(gin.outputs[0], inst.inputs["Points"])
    links.new(info.outputs["Geometry"], inst.inputs["Instance"])
    links.new(inst.outputs["Instances"], gout.inputs[0])
    mod = target.modifiers.new("Scatter", "NODES")
    mod.node_group = group


def test_geometry_nodes_instances_with_world_matrices(export, empty_scene):
    points = scenes.grid("Points", size=4.0, n=2)  # 4 vertices at (+-2, +-2, 0)
    points.location = (0, 0, 5)
    cube = scenes.box("Cube", lo=(-0.1, -0.1, -0.1), hi=(0.1, 0.1, 0.1))
    cube.hide_render = True  # the original stays out; its instances render
    _instance_on_points(points, cube)
    bpy.context.view_layer.update()
    geo = export.export_scene(bpy.context, "shadow")
    instanced = [n for n in geo.objects if n.startswith("Points/")]
    assert len(instanced) == 4
    centres = []
    for i, name in enumerate(geo.objects):
        if name.startswith("Points/"):
            centres.append(geo.vertices[geo.triangles[geo.triangle_object == i].ravel()].mean(axis=0))
    centres = np.array(sorted(map(tuple, np.round(centres, 4))))
    np.testing.assert_allclose(centres, [(-2, -2, 5), (-2, 2, 5), (2, -2, 5), (2, 2, 5)], atol=1e-4)


def test_a_ray_box_leaves_out_objects_wholly_outside_it(export, empty_scene):
    """scan_scene reads positions only; export(ray_box) then skips objects whose world vertices
    miss the box on some axis (their triangles are never read) and keeps any that touch it.
    The scan's magnitude is that of the whole scene, box or not."""
    scenes.grid(n=3)                      # z = 0, [-2, 2]^2
    scenes.box("Box")                     # z in [0.5, 1.5]
    far = scenes.box("Far")
    far.location = (-20, 0, 0)            # x in [-20.5, -19.5]
    bpy.context.view_layer.update()
    scan = export.scan_scene(bpy.context, "shadow")
    whole = scan.export()
    assert sorted(whole.objects) == ["Box", "Far", "Grid"]
    assert scan.magnitude == pytest.approx(20.5) and scan.magnitude == float(np.abs(whole.vertices).max())
    above = scan.export(ray_box=((-1.0, -1.0, 1e-6), (1.0, 1.0, 3.0)))  # just above the grid
    assert above.objects == ["Box"] and above.skipped == {"out of every ray's reach": 2}
    assert above.triangles.shape == (12, 3) and above.vertex_base == {"Box": 0}
    touching = scan.export(ray_box=((-1.0, -1.0, 0.0), (1.0, 1.0, 3.0)))  # down to z = 0
    assert sorted(touching.objects) == ["Box", "Grid"]
    np.testing.assert_array_equal(touching.triangles[touching.triangle_object == touching.objects.index("Box")],
                                  above.triangles + touching.vertex_base["Box"])
