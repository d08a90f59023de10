# SPDX-License-Identifier: GPL-3.0-or-later
"""Camera rays against Blender's own projection, bpy_extras.object_utils.world_to_camera_view."""
import bpy
import numpy as np
import pytest
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

import addon_scenes as scenes

CONFIGS = [
    dict(type="PERSP", res=(64, 48)),
    dict(type="PERSP", res=(48, 64)),                                # portrait: AUTO fits vertically
    dict(type="PERSP", res=(64, 48), fit="VERTICAL"),
    dict(type="PERSP", res=(48, 64), fit="HORIZONTAL"),
    dict(type="PERSP", res=(64, 48), shift=(0.2, -0.15)),
    dict(type="PERSP", res=(64, 48), aspect=(2.0, 1.0)),
    dict(type="PERSP", res=(64, 48), aspect=(1.0, 3.0), fit="VERTICAL"),
    dict(type="PERSP", res=(50, 60), aspect=(1.5, 1.0)),             # AUTO flips with the aspect
    # world_to_camera_view frames the unrounded size, the render the rounded one (res*pct//100):
    # pick sizes that round exactly (25x19); test_cycles covers a rounding size.
    dict(type="PERSP", res=(100, 76), pct=25),
    dict(type="PERSP", res=(64, 48), scale=(2.0, 1.0, 0.5)),         # object scale is ignored
    dict(type="ORTHO", res=(64, 48)),
    dict(type="ORTHO", res=(48, 64), shift=(-0.3, 0.1), aspect=(1.0, 2.0)),
    dict(type="ORTHO", res=(64, 48), fit="VERTICAL", pct=50),
]


def configure(scene, cfg):
    cam = scenes.camera(location=(3.0, -4.0, 2.5), target=(0.2, 0.1, 0.0), lens=28.0)
    c = cam.data
    c.type = cfg["type"]
    c.ortho_scale = 5.5
    c.sensor_width, c.sensor_height = 36.0, 20.0
    c.sensor_fit = cfg.get("fit", "AUTO")
    c.shift_x, c.shift_y = cfg.get("shift", (0.0, 0.0))
    c.clip_start, c.clip_end = 0.25, 80.0
    r = scene.render
    r.resolution_x, r.resolution_y = cfg["res"]
    r.resolution_percentage = cfg.get("pct", 100)
    r.pixel_aspect_x, r.pixel_aspect_y = cfg.get("aspect", (1.0, 1.0))
    cam.scale = cfg.get("scale", (1.0, 1.0, 1.0))
    bpy.context.view_layer.update()
    return cam


def params_of(ext, scene, cam):
    export = __import__(ext.__name__ + ".addon.export", fromlist=["camera_params"])
    return export.camera_params(scene, cam)


@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda c: "-".join(f"{k}{v}" for k, v in c.items()))
def test_pixel_centres_project_back_to_themselves(ext, core, empty_scene, cfg):
    scene = empty_scene
    cam = configure(scene, cfg)
    params = params_of(ext, scene, cam)
    w, h = params.size
    assert (w, h) == (cfg["res"][0] * cfg.get("pct", 100) // 100, cfg["res"][1] * cfg.get("pct", 100) // 100)
    o, d, tmin, tmax = core.camera.camera_rays(params, np.array(cam.matrix_world))
    assert o.shape == d.shape == (w * h, 3) and o.dtype == np.float32
    assert (tmin, tmax) == pytest.approx((0.25, 80.0))
    rng = np.random.default_rng(1)
    picks = np.unique(np.concatenate([[0, w - 1, (h - 1) * w, h * w - 1, (h // 2) * w + w // 2],
                                      rng.integers(0, w * h, 40)]))
    for i in picks:
        py, px = divmod(int(i), w)
        for t in (0.5, 3.7, 20.0):
            p = o[i].astype(np.float64) + t * d[i].astype(np.float64)
            ndc = world_to_camera_view(scene, cam, Vector(p))
            assert ndc.x == pytest.approx((px + 0.5) / w, abs=2e-5), (px, py, t)
            assert ndc.y == pytest.approx((py + 0.5) / h, abs=2e-5), (px, py, t)
            # t is the distance along the view axis, which is what clip distances measure
            assert ndc.z == pytest.approx(t, rel=1e-5), (px, py, t)


@pytest.mark.parametrize("cfg", CONFIGS[::3], ids=lambda c: c["type"] + str(c["res"]))
def test_projection_and_frame_test_match_blender(ext, core, empty_scene, cfg):
    scene = empty_scene
    cam = configure(scene, cfg)
    params = params_of(ext, scene, cam)
    pts = np.random.default_rng(2).uniform(-6, 6, (300, 3))
    x, y, depth = core.camera.project_points(params, np.array(cam.matrix_world), pts)
    inside = core.camera.in_frame(params, np.array(cam.matrix_world), pts)
    expected_inside = 0
    for k, p in enumerate(pts):
        ndc = world_to_camera_view(scene, cam, Vector(p))
        assert depth[k] == pytest.approx(ndc.z, rel=1e-5, abs=1e-5)  # mathutils is float32
        if ndc.z > 0.1:
            assert x[k] == pytest.approx(ndc.x, rel=1e-5, abs=1e-5) and y[k] == pytest.approx(ndc.y, rel=1e-5, abs=1e-5)
        want = 0 <= ndc.x <= 1 and 0 <= ndc.y <= 1 and 0.25 <= ndc.z <= 80.0
        assert bool(inside[k]) == want
        expected_inside += want
    assert 0 < expected_inside < len(pts)  # the sample covers both cases


def test_unsupported_camera_is_refused(core):
    with pytest.raises(ValueError, match="PANO"):
        core.camera.CameraParams(type="PANO")
    with pytest.raises(ValueError, match="empty"):
        core.camera.CameraParams(resolution_x=1, resolution_percentage=50)
