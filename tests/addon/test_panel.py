# SPDX-License-Identifier: GPL-3.0-or-later
"""The sidebar panel's draw(), recorded: buttons, progress only while running, last-run summary.
And the compare operator's own checks."""
import json
import os
import sys

import bpy
import numpy as np
import pytest

import addon_scenes as scenes
from addon_env import ROOT

sys.path.insert(0, os.path.join(ROOT, "demo"))
import panel_image  # noqa: E402


def kinds(rows, kind):
    return [payload for k, _, payload in rows if k == kind]


def test_panel_buttons_progress_and_summary(empty_scene):
    g = scenes.grid(n=5)
    scenes.point_light(radius=0.1)  # a light with size: every sample is a ray of its own
    scenes.select_only(g)
    rows = panel_image.record(bpy.context)
    labels = [label for label, _ in kinds(rows, "operator")]
    assert labels == ["Bake Light Visibility", "Bake Camera Visibility", "Cast Camera Rays", "Compare with Embree",
                      "Show Baked Attribute"]
    assert not kinds(rows, "progress") and "Nothing run yet" in kinds(rows, "label")
    s = empty_scene.sightline
    s.running, s.progress, s.status = True, 0.25, "Bake Light Visibility"
    rows = panel_image.record(bpy.context)
    (factor, text), = kinds(rows, "progress")
    assert factor == pytest.approx(0.25) and "25%" in text and "Esc" in text
    assert not any(enabled for label, enabled in kinds(rows, "operator")[:4])
    s.running = False
    bpy.ops.sightline.bake_light_visibility(samples=2)
    labels = kinds(panel_image.record(bpy.context), "label")
    assert "Light visibility" in labels and f"Rays: {2 * 25:,}" in labels
    assert any(x.startswith("Speed: ") and "Mrays/s" in x for x in labels)


def test_show_attribute_sets_solid_attribute_shading(empty_scene):
    g = scenes.grid(n=5)
    scenes.point_light()
    scenes.select_only(g)
    assert bpy.ops.sightline.show_attribute.poll()
    with pytest.raises(RuntimeError, match="Nothing baked yet"):
        bpy.ops.sightline.show_attribute()
    bpy.ops.sightline.bake_light_visibility(samples=1, attribute="A")
    bpy.ops.sightline.bake_light_visibility(samples=1, attribute="B")
    assert bpy.ops.sightline.show_attribute(attribute="A") == {"FINISHED"}
    assert g.data.color_attributes.active_color.name == "A"
    shading = empty_scene.display.shading
    assert (shading.type, shading.color_type) == ("SOLID", "VERTEX")


def test_compare_operator_report(empty_scene, tmp_path):
    scenes.grid(n=11)
    scenes.box()
    scenes.point_light(radius=0.2)
    scenes.camera()
    empty_scene.render.resolution_x, empty_scene.render.resolution_y = 32, 24
    path = str(tmp_path / "sub" / "report.json")
    assert bpy.ops.sightline.compare_with_embree(report_path=path, samples=2, repeats=1) == {"FINISHED"}
    r = json.load(open(path))
    assert {"rays", "disagreements", "sightline_mrays_per_s", "embreex_mrays_per_s", "seconds"} <= set(r)
    assert r["camera_rays"] == 32 * 24 and r["shadow_rays"] > 0 and r["rays"] == r["camera_rays"] + r["shadow_rays"]
    assert r["disagreements"] <= 1e-4 * r["rays"]
    assert r["sightline_mrays_per_s"] > 0 and r["embreex_mrays_per_s"] > 0 and r["seconds"] > 0
    s = empty_scene.sightline
    assert s.last_disagreement == pytest.approx(r["disagreement_fraction"])
    assert s.last_rays == r["rays"]


def test_compare_without_embreex_says_so(empty_scene, monkeypatch):
    scenes.grid(n=3)
    scenes.camera()
    monkeypatch.setitem(sys.modules, "embreex", None)  # as in a Blender without embreex
    with pytest.raises(RuntimeError, match="embreex is not importable"):
        bpy.ops.sightline.compare_with_embree()


def test_cast_image_file_types(empty_scene, tmp_path):
    scenes.grid(n=3)
    scenes.camera()
    empty_scene.render.resolution_x, empty_scene.render.resolution_y = 16, 12
    exr_path = str(tmp_path / "c.exr")
    assert bpy.ops.sightline.cast_camera_rays(image_path=exr_path) == {"FINISHED"}
    assert os.path.getsize(exr_path) > 0
    with pytest.raises(RuntimeError, match=r"\.exr or \.npz"):
        bpy.ops.sightline.cast_camera_rays(image_path=str(tmp_path / "c.png"))
    img = bpy.data.images["Sightline Camera"]
    assert tuple(img.size) == (16, 12) and img["sightline_objects"] == "Grid"
    px = np.empty(16 * 12 * 4, np.float32)
    img.pixels.foreach_get(px)
    assert px.reshape(-1, 4)[:, 2].max() == 1.0
