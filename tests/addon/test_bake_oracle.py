# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators of the installed zip against an exact analytic oracle: a grid under a box, lit by
a point light of radius 0 and seen by a camera. Vertices whose segment to the light (or the
camera) crosses the box get 0, the others 1; vertices near a boundary are left out."""
import importlib.util
import os

import bpy
import numpy as np
import pytest
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

import addon_scenes as scenes
from addon_env import ROOT
from addon_jobs import camera_job, light_job

LIGHT = (0.3, 0.2, 4.0)
BOX = ((-0.5, -0.5, 0.5), (0.5, 0.5, 1.5))
MARGIN = 2e-3


def bench_bake_check():
    """bench/bake_check.py, loaded from its file: its reference needs only bpy and mathutils."""
    spec = importlib.util.spec_from_file_location("bench_bake_check", os.path.join(ROOT, "bench", "bake_check.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def oracle_scene(empty_scene):
    g = scenes.grid(n=41)
    b = scenes.box(lo=BOX[0], hi=BOX[1])
    scenes.point_light(location=LIGHT, radius=0.0)
    cam = scenes.camera(location=(4.0, -3.5, 3.0), target=(0.0, 0.0, 0.3), lens=35.0)
    r = empty_scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = 64, 48, 100
    scenes.select_only(g)
    return g, b, cam


def light_oracle(points):
    blocked, certain = scenes.blocked_with_margin(points, np.broadcast_to(LIGHT, points.shape), *BOX, MARGIN)
    return (~blocked).astype(float), certain


def camera_oracle(scene, cam, points):
    loc = np.array(cam.matrix_world.translation)
    if cam.data.type == "ORTHO":  # towards the camera plane along the view axis
        forward = np.array(cam.matrix_world.to_3x3().normalized()) @ np.array([0.0, 0.0, -1.0])
        targets = points - np.outer((points - loc) @ forward, forward)
    else:
        targets = np.broadcast_to(loc, points.shape)
    blocked, certain = scenes.blocked_with_margin(points, targets, *BOX, MARGIN)
    inside = np.zeros(len(points), bool)
    for i, p in enumerate(points):
        ndc = world_to_camera_view(scene, cam, Vector(p))
        inside[i] = 0 <= ndc.x <= 1 and 0 <= ndc.y <= 1 and ndc.z > cam.data.clip_start
        near_edge = min(abs(ndc.x), abs(ndc.x - 1), abs(ndc.y), abs(ndc.y - 1)) < MARGIN
        certain[i] &= not near_edge
    return (inside & ~blocked).astype(float), certain


@pytest.mark.parametrize("offset", ["NORMAL", "EPSILON", "SKIP"])
def test_light_visibility_matches_oracle(oracle_scene, offset):
    g, _, _ = oracle_scene
    assert bpy.ops.sightline.bake_light_visibility(samples=4, offset=offset) == {"FINISHED"}
    attr = g.data.color_attributes["LightVisibility"]
    assert (attr.data_type, attr.domain) == ("FLOAT_COLOR", "POINT")
    assert g.data.color_attributes.active_color.name == "LightVisibility"
    rgba = scenes.color_values(g, "LightVisibility")
    expected, certain = light_oracle(scenes.mesh_world_vertices(g))
    assert certain.mean() > 0.95 and 0 < expected[certain].mean() < 1  # both cases present
    np.testing.assert_array_equal(rgba[certain, 0], expected[certain])
    np.testing.assert_array_equal(rgba[:, 0], rgba[:, 1])
    assert np.all(rgba[:, 3] == 1.0)
    s = bpy.context.scene.sightline
    assert s.last_attribute == "LightVisibility"
    # A point light without size sends its 4 samples along one ray: it is traced once.
    if offset == "SKIP":  # re-casts past the origin's own faces count too
        assert s.last_rays > len(rgba)
    else:
        assert s.last_rays == len(rgba)


def test_identical_samples_are_traced_once_and_give_the_same_values(oracle_scene):
    """16 samples of a sizeless point light give exactly the 1-sample values from 1/16 of the
    rays; once the light has a radius, every sample is traced."""
    g, _, _ = oracle_scene
    s = bpy.context.scene.sightline
    assert bpy.ops.sightline.bake_light_visibility(samples=1, attribute="One") == {"FINISHED"}
    assert bpy.ops.sightline.bake_light_visibility(samples=16, attribute="Sixteen") == {"FINISHED"}
    n = len(g.data.vertices)
    assert s.last_rays == n
    np.testing.assert_array_equal(scenes.color_values(g, "One"), scenes.color_values(g, "Sixteen"))
    bpy.data.lights[0].shadow_soft_size = 0.3
    assert bpy.ops.sightline.bake_light_visibility(samples=16, attribute="Soft") == {"FINISHED"}
    assert s.last_rays == n * 16
    soft = scenes.color_values(g, "Soft")[:, 0]
    assert np.any((soft > 0) & (soft < 1))  # a penumbra now


@pytest.mark.parametrize("kind", ["PERSP", "ORTHO"])
def test_camera_visibility_matches_oracle(oracle_scene, kind):
    g, _, cam = oracle_scene
    cam.data.type = kind
    cam.data.ortho_scale = 4.5
    assert bpy.ops.sightline.bake_camera_visibility() == {"FINISHED"}
    rgba = scenes.color_values(g, "CameraVisibility")
    expected, certain = camera_oracle(bpy.context.scene, cam, scenes.mesh_world_vertices(g))
    assert certain.mean() > 0.9 and 0 < expected[certain].mean() < 1
    np.testing.assert_array_equal(rgba[certain, 0], expected[certain])


@pytest.mark.parametrize("kind", ["PERSP", "ORTHO"])
def test_camera_visibility_matches_oracle_when_rays_start_on_the_grid(oracle_scene, kind):
    """With the "skip own faces" offset the lines of sight start exactly on the grid, whose
    plane is a split plane of the tree (the grid stays in it: every ray starts on it)."""
    g, _, cam = oracle_scene
    cam.data.type = kind
    cam.data.ortho_scale = 4.5
    assert bpy.ops.sightline.bake_camera_visibility(offset="SKIP") == {"FINISHED"}
    rgba = scenes.color_values(g, "CameraVisibility")
    expected, certain = camera_oracle(bpy.context.scene, cam, scenes.mesh_world_vertices(g))
    np.testing.assert_array_equal(rgba[certain, 0], expected[certain])


@pytest.mark.xfail(strict=True, reason="known TA_A failure (DESIGN.md): an origin in a split plane; with the "
                   "\"skip own faces\" offset every line of sight starts in the grid's plane, a split plane of the "
                   "camera bake's tree, and some get a wrong answer")
def test_ta_a_traversal_matches_oracle_too(oracle_scene):
    # With the normal offset both bakes leave the grid out of the tree (no ray can reach it),
    # and over the box alone TA_A happens to meet no such plane.
    g, _, cam = oracle_scene
    assert bpy.ops.sightline.bake_camera_visibility(algorithm="TA_A", offset="SKIP") == {"FINISHED"}
    rgba = scenes.color_values(g, "CameraVisibility")
    expected, certain = camera_oracle(bpy.context.scene, cam, scenes.mesh_world_vertices(g))
    np.testing.assert_array_equal(rgba[certain, 0], expected[certain])


def test_camera_bake_leaves_out_what_no_ray_can_reach(oracle_scene):
    """Every line of sight leaves the grid upwards, towards the camera: the export does not
    read the grid's triangles, and the values are still the oracle's."""
    g, _, cam = oracle_scene
    assert bpy.ops.sightline.bake_camera_visibility() == {"FINISHED"}
    summary = bpy.context.scene.sightline.last_summary
    assert "1 objects, 12 triangles used; skipped: 1 out of every ray's reach" in summary
    rgba = scenes.color_values(g, "CameraVisibility")
    expected, certain = camera_oracle(bpy.context.scene, cam, scenes.mesh_world_vertices(g))
    np.testing.assert_array_equal(rgba[certain, 0], expected[certain])


def test_light_bake_leaves_out_what_no_ray_can_reach(oracle_scene):
    """The grid lies in z = 0 and every shadow ray starts just above it and runs up to the
    light: the bake's box, known before its rays, leaves the grid out, so the export does not
    read the grid's triangles; only the box's 12 are used, and the values are still the
    oracle's (test_light_visibility_matches_oracle checks all three offsets)."""
    g, _, _ = oracle_scene
    assert bpy.ops.sightline.bake_light_visibility(samples=1) == {"FINISHED"}
    summary = bpy.context.scene.sightline.last_summary
    assert "1 objects, 12 triangles used; skipped: 1 out of every ray's reach" in summary
    rgba = scenes.color_values(g, "LightVisibility")
    expected, certain = light_oracle(scenes.mesh_world_vertices(g))
    np.testing.assert_array_equal(rgba[certain, 0], expected[certain])


@pytest.mark.parametrize("method", ["normal", "epsilon", "skip"])
def test_a_light_bake_left_to_what_its_rays_reach_bakes_what_one_over_everything_bakes(oracle_scene, method):
    """A light bake exports only the objects that meet its rays' box (light_reach_box, known
    before any ray) and builds its tree over what lies inside it. With the normal offset every
    shadow ray starts just above the grid, so the grid is not even read; the other offsets
    start their rays on the grid itself (tmin, or skipping its own faces), so it stays. The
    values are those of a bake whose export and tree keep every triangle (cull=False)."""
    values = {}
    for cull in (True, False):
        job = light_job(samples=1, method=method, cull=cull)
        job.run_compute()
        assert job.error is None
        values[cull] = job.values
        exported, culled = job.geometry.triangle_count, job.culled
        if not cull:
            assert (exported, culled) == (3212, 0) and job.geometry.skipped == {}
        elif method != "normal":
            assert (exported, culled) == (3212, 0)
        else:
            assert (exported, culled) == (12, 0) and job.geometry.skipped == {"out of every ray's reach": 1}
    np.testing.assert_array_equal(values[True], values[False])


def test_corner_domain_takes_each_corners_vertex(oracle_scene):
    g, _, _ = oracle_scene
    bpy.ops.sightline.bake_light_visibility(samples=1, attribute="Corners", domain="CORNER")
    attr = g.data.color_attributes["Corners"]
    assert attr.domain == "CORNER"
    corners = scenes.color_values(g, "Corners")[:, 0]
    loop_vert = np.empty(len(g.data.loops), np.int64)
    g.data.loops.foreach_get("vertex_index", loop_vert)
    expected, certain = light_oracle(scenes.mesh_world_vertices(g))
    ok = certain[loop_vert]
    np.testing.assert_array_equal(corners[ok], expected[loop_vert][ok])


def test_visible_shadow_off_removes_the_occluder(oracle_scene):
    g, b, _ = oracle_scene
    b.visible_shadow = False
    bpy.ops.sightline.bake_light_visibility(samples=1)
    assert np.all(scenes.color_values(g, "LightVisibility")[:, 0] == 1.0)


def test_hide_render_and_disabled_collection_remove_the_occluder(oracle_scene):
    g, b, _ = oracle_scene
    b.hide_render = True
    bpy.ops.sightline.bake_light_visibility(samples=1)
    assert np.all(scenes.color_values(g, "LightVisibility")[:, 0] == 1.0)
    b.hide_render = False
    coll = bpy.data.collections.new("Hidden")
    bpy.context.scene.collection.children.link(coll)
    bpy.context.scene.collection.objects.unlink(b)
    coll.objects.link(b)
    coll.hide_render = True
    bpy.ops.sightline.bake_light_visibility(samples=1)
    assert np.all(scenes.color_values(g, "LightVisibility")[:, 0] == 1.0)
    coll.hide_render = False
    bpy.ops.sightline.bake_light_visibility(samples=1)
    assert scenes.color_values(g, "LightVisibility")[:, 0].min() == 0.0


def test_collection_instance_occludes_like_the_original(oracle_scene):
    g, b, _ = oracle_scene
    coll = bpy.data.collections.new("BoxColl")
    coll.objects.link(b)
    bpy.context.scene.collection.objects.unlink(b)
    inst = bpy.data.objects.new("BoxInstance", None)
    inst.instance_type = "COLLECTION"
    inst.instance_collection = coll
    bpy.context.scene.collection.objects.link(inst)  # the collection itself is not in the scene
    bpy.ops.sightline.bake_light_visibility(samples=1)
    rgba = scenes.color_values(g, "LightVisibility")
    expected, certain = light_oracle(scenes.mesh_world_vertices(g))
    np.testing.assert_array_equal(rgba[certain, 0], expected[certain])
    # moved instance: the shadow moves with its world matrix
    inst.location = (1.0, 0.0, 0.0)
    bpy.context.view_layer.update()
    bpy.ops.sightline.bake_light_visibility(samples=1)
    moved = scenes.color_values(g, "LightVisibility")[:, 0]
    lo, hi = np.array(BOX[0]) + (1, 0, 0), np.array(BOX[1]) + (1, 0, 0)
    pts = scenes.mesh_world_vertices(g)
    blocked, certain = scenes.blocked_with_margin(pts, np.broadcast_to(LIGHT, pts.shape), lo, hi, MARGIN)
    np.testing.assert_array_equal(moved[certain], (~blocked[certain]).astype(float))


def test_light_with_shadows_off_is_skipped_with_a_reason(oracle_scene):
    bpy.data.lights["Light"].use_shadow = False
    with pytest.raises(RuntimeError, match="use_shadow"):
        bpy.ops.sightline.bake_light_visibility()


def test_large_camera_bake_gives_the_same_values(oracle_scene):
    """The camera bake made after the export (more lines of sight than are made before it)
    exports the grid and leaves it out of the tree one by one, with the same values."""
    values = {}
    for plan_first in (1 << 30, 0):
        job = camera_job(plan_before_export_rays=plan_first)
        job.run_compute()
        assert job.error is None
        values[plan_first] = job.values
        assert (job.geometry.triangle_count, job.culled) == ((12, 0) if plan_first else (3212, 3200))
    np.testing.assert_array_equal(values[1 << 30], values[0])


def test_light_visibility_matches_mathutils_under_a_curved_occluder(empty_scene):
    """A subdivided monkey over the grid: no analytic oracle, so mathutils' own BVHTree casts
    the reference, from every vertex (1e-4 up) to the light over the monkey's evaluated
    world-space triangles. Every vertex must agree. The reference is bench/bake_check.py's,
    which makes the same check on the bench's 100k-vertex bake scene, where Cycles' SHADOW
    bake does not."""
    g = scenes.grid(n=41)
    bpy.ops.mesh.primitive_monkey_add(size=1.6, location=(0.1, -0.2, 1.2))
    bpy.context.active_object.modifiers.new("subsurf", "SUBSURF").levels = 1
    light = scenes.point_light(location=LIGHT, radius=0.0)
    scenes.select_only(g)
    assert bpy.ops.sightline.bake_light_visibility(samples=1) == {"FINISHED"}
    ours = scenes.color_values(g, "LightVisibility")[:, 0]

    expected = bench_bake_check().reference_visibility(bpy.context.scene, g, light)
    assert len(expected) == len(ours)
    assert 0.05 < 1 - expected.mean() < 0.6  # a real shadow, and light around it
    np.testing.assert_array_equal(ours, expected)
