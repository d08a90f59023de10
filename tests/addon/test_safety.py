# SPDX-License-Identifier: GPL-3.0-or-later
"""A bake that is refused, fails or is cancelled changes nothing; a finished bake is one undo step."""

import bpy
import numpy as np
import pytest

import addon_scenes as scenes
from addon_jobs import light_job


@pytest.fixture
def lit_grid(empty_scene):
    g = scenes.grid(n=11)
    scenes.box()
    scenes.point_light(radius=0.0)
    scenes.select_only(g)
    return g


def put_old_attribute(ob, name="LightVisibility", value=0.25):
    attr = ob.data.color_attributes.new(name, "FLOAT_COLOR", "POINT")
    attr.data.foreach_set("color", np.full(len(ob.data.vertices) * 4, value, np.float32))


def test_edit_mode_is_refused_by_poll(lit_grid):
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        assert not bpy.ops.sightline.bake_light_visibility.poll()
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")
    assert bpy.ops.sightline.bake_light_visibility.poll()


def test_refusal_of_one_mesh_leaves_every_mesh_unchanged(lit_grid):
    g = lit_grid
    put_old_attribute(g)
    other = scenes.grid(name="Subdivided", n=5, z=-1.0)
    other.modifiers.new("Subdivision", "SUBSURF")  # changes the vertex count: refused
    g.select_set(True)
    other.select_set(True)
    with pytest.raises(RuntimeError, match="vertex count"):
        bpy.ops.sightline.bake_light_visibility(samples=1)
    assert np.all(scenes.color_values(g, "LightVisibility") == 0.25)
    assert "LightVisibility" not in other.data.color_attributes


def test_objects_sharing_one_mesh_are_refused(lit_grid):
    twin = bpy.data.objects.new("Twin", lit_grid.data)
    bpy.context.scene.collection.objects.link(twin)
    twin.location.x = 5
    lit_grid.select_set(True)
    twin.select_set(True)
    with pytest.raises(RuntimeError, match="share one mesh"):
        bpy.ops.sightline.bake_light_visibility(samples=1)
    assert "LightVisibility" not in lit_grid.data.color_attributes
    scenes.select_only(twin)
    assert bpy.ops.sightline.bake_light_visibility(samples=1) == {"FINISHED"}


def test_non_color_attribute_of_that_name_is_refused(lit_grid):
    lit_grid.data.attributes.new("Taken", "FLOAT", "POINT")
    with pytest.raises(RuntimeError, match="non-color attribute"):
        bpy.ops.sightline.bake_light_visibility(attribute="Taken")
    assert lit_grid.data.attributes["Taken"].data_type == "FLOAT"


def test_linked_mesh_is_refused(lit_grid, tmp_path):
    lib_path = str(tmp_path / "lib.blend")
    g = lit_grid
    bpy.data.libraries.write(lib_path, {g.data}, fake_user=True)
    with bpy.data.libraries.load(lib_path, link=True) as (src, dst):
        dst.meshes = ["Grid"]
    linked = dst.meshes[0]
    assert linked.library is not None
    ob = bpy.data.objects.new("LinkedGrid", linked)
    bpy.context.scene.collection.objects.link(ob)
    scenes.select_only(ob)
    with pytest.raises(RuntimeError, match="linked library"):
        bpy.ops.sightline.bake_light_visibility()
    assert "LightVisibility" not in linked.color_attributes


def test_cancelled_job_changes_nothing(lit_grid):
    """The modal path cancels through the job's tracker (Esc); the job then never applies."""
    g = lit_grid
    put_old_attribute(g)
    job = light_job(samples=4)
    job.tracker.cancel()
    job.run_compute()
    assert job.cancelled and job.error is None and job.values is None
    assert np.all(scenes.color_values(g, "LightVisibility") == 0.25)
    # the same job uncancelled does produce values (so the test above could fail)
    job2 = light_job(samples=4)
    job2.run_compute()
    assert job2.error is None and job2.values is not None and job2.values.min() == 0.0
    # the panel's bar is full; the sizeless point light's 4 samples are one ray, traced once
    assert job2.tracker.fraction() == 1.0 and job2.tracker.rays == len(job2.receivers)


def test_successful_bake_replaces_the_old_attribute(lit_grid):
    put_old_attribute(lit_grid)
    assert bpy.ops.sightline.bake_light_visibility(samples=1) == {"FINISHED"}
    values = scenes.color_values(lit_grid, "LightVisibility")[:, 0]
    assert set(np.unique(values)) <= {0.0, 1.0} and values.max() == 1.0
    assert [a.name for a in lit_grid.data.color_attributes].count("LightVisibility") == 1


def test_each_bake_is_one_undo_step(lit_grid):
    bpy.ops.ed.undo_push(message="start")
    # (context, undo=True): push undo as a button in the UI does (scripts default to no push)
    bpy.ops.sightline.bake_light_visibility("EXEC_DEFAULT", True, samples=1, attribute="First")
    bpy.ops.sightline.bake_light_visibility("EXEC_DEFAULT", True, samples=1, attribute="Second")
    names = lambda: {a.name for a in bpy.data.objects["Grid"].data.color_attributes}  # noqa: E731
    assert {"First", "Second"} <= names()
    bpy.ops.ed.undo()
    assert "First" in names() and "Second" not in names()
    bpy.ops.ed.undo()
    assert not ({"First", "Second"} & names())
