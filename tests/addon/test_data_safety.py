# SPDX-License-Identifier: GPL-3.0-or-later
"""Data safety of the bake operators (issue 5): on each scene that cannot be baked they give
a clear report, change nothing (safety_state.snapshot, values included) and do not crash; a
failed or cancelled bake leaves existing attributes exactly as they were; undo restores the
previous values; baking twice gives identical results."""
import importlib
import threading
import time

import bmesh
import bpy
import numpy as np
import pytest

import addon_scenes as scenes
from addon_env import MODULE
from addon_jobs import light_job
from safety_state import differences, snapshot

BAKES = ["bake_light_visibility", "bake_camera_visibility"]


def bake(name, **options):
    return getattr(bpy.ops.sightline, name)(**options)


def old_attribute(ob, name, value=0.25):
    attr = ob.data.color_attributes.new(name, "FLOAT_COLOR", "POINT")
    attr.data.foreach_set("color", np.full(len(ob.data.vertices) * 4, value, np.float32))


def attribute_for(op):
    return "LightVisibility" if op == "bake_light_visibility" else "CameraVisibility"


@pytest.fixture
def scene(empty_scene):
    """A grid under a box, a point light and a camera; the grid selected, with old values
    in both bake attributes so that any write would show."""
    g = scenes.grid(n=9)
    scenes.box()
    scenes.point_light(radius=0.0)
    scenes.camera()
    scenes.select_only(g)
    old_attribute(g, "LightVisibility")
    old_attribute(g, "CameraVisibility", 0.5)
    return g


def refused(op, match, **options):
    """The operator refuses with a message matching `match`, and nothing changes."""
    before = snapshot()
    with pytest.raises(RuntimeError, match=match):
        bake(op, **options)
    assert differences(before, snapshot()) == []


@pytest.mark.parametrize("op", BAKES)
def test_mesh_in_edit_mode_is_refused_and_its_unsaved_edits_survive(scene, op):
    bpy.context.view_layer.objects.active = scene
    bpy.ops.object.mode_set(mode="EDIT")
    bm = bmesh.from_edit_mesh(scene.data)
    bm.verts.ensure_lookup_table()
    bm.verts[0].co.z = 0.75  # an edit not yet written back to the mesh
    bmesh.update_edit_mesh(scene.data)
    with pytest.raises(RuntimeError, match="Object Mode"):
        bake(op)
    bpy.ops.object.mode_set(mode="OBJECT")
    assert scene.data.vertices[0].co.z == pytest.approx(0.75)
    assert np.all(scenes.color_values(scene, attribute_for(op)) == (0.25 if op == "bake_light_visibility" else 0.5))


@pytest.mark.parametrize("op", BAKES)
def test_linked_library_mesh_is_refused(scene, op, tmp_path):
    lib_path = str(tmp_path / "lib.blend")
    bpy.data.libraries.write(lib_path, {scene.data}, fake_user=True)
    with bpy.data.libraries.load(lib_path, link=True) as (src, dst):
        dst.meshes = [scene.data.name]
    linked = bpy.data.objects.new("LinkedGrid", dst.meshes[0])
    bpy.context.scene.collection.objects.link(linked)
    linked.location.x = 6
    # The local grid and the linked one together: the whole bake is refused, the local grid too.
    scenes.select_only(scene, linked)
    refused(op, "linked library")


@pytest.mark.parametrize("op", BAKES)
@pytest.mark.parametrize("kind", ["EMPTY", "LIGHT", "CAMERA", "CURVE_WITHOUT_POINTS"])
def test_object_without_geometry_is_refused(scene, op, kind):
    if kind == "EMPTY":
        ob = scenes.link(bpy.data.objects.new("Empty", None))
    elif kind == "CURVE_WITHOUT_POINTS":
        ob = scenes.link(bpy.data.objects.new("Curve", bpy.data.curves.new("Curve", "CURVE")))
    else:
        ob = bpy.data.objects[{"LIGHT": "Light", "CAMERA": "Camera"}[kind]]
    scenes.select_only(ob)
    refused(op, "Select one or more mesh objects")


@pytest.mark.parametrize("op", BAKES)
def test_empty_selection_is_refused(scene, op):
    scenes.select_only()
    refused(op, "Select one or more mesh objects")


def test_scene_without_lights_is_refused(scene):
    for light in [ob for ob in bpy.data.objects if ob.type == "LIGHT"]:
        bpy.data.objects.remove(light)
    refused("bake_light_visibility", "No shadow-casting lights")


def test_scene_without_camera_is_refused(scene):
    bpy.data.objects.remove(bpy.data.objects["Camera"])
    assert bpy.context.scene.camera is None
    refused("bake_camera_visibility", "no active camera")


@pytest.mark.parametrize("op", BAKES)
def test_zero_vertex_mesh_is_refused(scene, op):
    me = bpy.data.meshes.new("Nothing")
    ob = scenes.link(bpy.data.objects.new("Nothing", me))
    scenes.select_only(ob)
    refused(op, "no vertices|0 vertices|empty")


@pytest.mark.parametrize("op", BAKES)
def test_zero_vertex_mesh_among_others_refuses_all(scene, op):
    ob = scenes.link(bpy.data.objects.new("Nothing", bpy.data.meshes.new("Nothing")))
    scenes.select_only(scene, ob)
    refused(op, "no vertices|0 vertices|empty")


@pytest.mark.parametrize("op", BAKES)
@pytest.mark.parametrize("modifier", ["SUBSURF", "DECIMATE"])
def test_topology_changing_modifier_is_refused(scene, op, modifier):
    mod = scene.modifiers.new("Changes", modifier)
    if modifier == "DECIMATE":
        mod.ratio = 0.3
    refused(op, "vertex count")


def test_light_inside_closed_geometry_bakes_dark(empty_scene):
    """A point light shut inside a closed box: the bake runs and no grid vertex sees it."""
    g = scenes.grid(n=9)
    scenes.box(lo=(-1.5, -1.5, 1.0), hi=(1.5, 1.5, 2.0))
    scenes.point_light(location=(0.1, -0.2, 1.5), radius=0.0)
    scenes.select_only(g)
    assert bake("bake_light_visibility", samples=2) == {"FINISHED"}
    values = scenes.color_values(g, "LightVisibility")
    assert np.all(values[:, :3] == 0.0) and np.all(values[:, 3] == 1.0)


def test_light_inside_the_baked_mesh_itself(empty_scene):
    """The receiver is the closed box around the light. Surfaces are double-sided, so whether
    a corner counts as lit (from inside) is the add-on's choice; what must hold is a finished
    bake, values in [0, 1], and the same answer at all eight corners (the scene is symmetric)."""
    box = scenes.box(lo=(-1, -1, -1), hi=(1, 1, 1))
    scenes.point_light(location=(0.0, 0.0, 0.0), radius=0.0)
    scenes.select_only(box)
    assert bake("bake_light_visibility", samples=1) == {"FINISHED"}
    values = scenes.color_values(box, "LightVisibility")
    assert values.shape == (8, 4) and np.all((values >= 0) & (values <= 1))
    assert np.all(values[:, :3] == values[0, 0])


def test_cancel_in_the_middle_of_a_bake_changes_nothing(scene):
    """The native batch is cancelled from another thread while it runs: no values, and the
    old attribute is exactly as it was."""
    big = scenes.grid(name="Big", n=160, z=-0.5)
    old_attribute(big, "LightVisibility", 0.125)
    scenes.select_only(big)
    # A light with size, so that all 256 samples are traced (6.5M rays, about a second): the
    # scene's sizeless light traces one per vertex, 26k rays, which may all finish between two
    # looks at the progress (a fresh-clone run of bpy 5.3 did).
    bpy.data.objects["Light"].data.shadow_soft_size = 0.5
    before = snapshot()
    job = light_job(samples=256)
    worker = threading.Thread(target=job.run_compute)
    worker.start()
    deadline = time.monotonic() + 60
    while job.tracker.fraction() == 0.0 and worker.is_alive() and time.monotonic() < deadline:
        time.sleep(0.001)
    job.tracker.cancel()
    worker.join()
    assert job.cancelled, "the batch finished before the cancel: make it bigger"
    assert job.error is None and job.values is None
    assert job.tracker.fraction() < 1.0
    assert differences(before, snapshot()) == []


@pytest.mark.parametrize("op", BAKES)
def test_undo_restores_the_replaced_values(scene, op):
    name = attribute_for(op)
    old = scenes.color_values(scene, name).copy()
    bpy.ops.ed.undo_push(message="before the bake")
    # (context, undo=True): push an undo step as a button in the UI does
    assert getattr(bpy.ops.sightline, op)("EXEC_DEFAULT", True) == {"FINISHED"}
    assert not np.array_equal(scenes.color_values(bpy.data.objects["Grid"], name), old)
    bpy.ops.ed.undo()
    grid = bpy.data.objects["Grid"]  # undo rebuilds the data: look it up again
    assert np.array_equal(scenes.color_values(grid, name), old)
    assert [a.name for a in grid.data.color_attributes].count(name) == 1


@pytest.mark.parametrize("op,options", [("bake_light_visibility", {"samples": 8}),
                                        ("bake_light_visibility", {"samples": 8, "algorithm": "TA_A"}),
                                        ("bake_camera_visibility", {})])
def test_baking_twice_gives_identical_results(scene, op, options):
    scenes.point_light(name="Soft", location=(-1.0, 1.5, 3.0), radius=0.4)  # sampled: seeds matter
    name = attribute_for(op)
    assert bake(op, **options) == {"FINISHED"}
    first = scenes.color_values(scene, name).copy()
    assert bake(op, **options) == {"FINISHED"}
    second = scenes.color_values(scene, name)
    assert first.tobytes() == second.tobytes()
    assert not np.all(first[:, 0] == first[0, 0]), "a constant result would not show a difference"


def test_bake_failing_at_write_time_writes_no_mesh(scene):
    """All or nothing: the second receiver disappears while the bake computes (the modal path
    lets the user edit meanwhile), so writing fails, and the first mesh keeps its old values."""
    other = scenes.grid(name="Other", n=5, z=-1.0)
    old_attribute(other, "LightVisibility", 0.75)
    scenes.select_only(scene, other)
    common = importlib.import_module(MODULE + ".addon.operators.common")
    job = light_job(samples=2)
    job.run_compute()
    assert job.error is None and job.values is not None
    bpy.data.objects.remove(other)
    before = snapshot()
    with pytest.raises(common.UserError, match="nothing was changed"):
        job.apply(bpy.context, None)
    assert differences(before, snapshot()) == []
    assert np.all(scenes.color_values(scene, "LightVisibility") == 0.25)
