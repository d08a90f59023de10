# SPDX-License-Identifier: GPL-3.0-or-later
"""cast_camera_rays against Blender's own render: a tiny Cycles render's Depth and IndexOB passes."""
import bpy
import numpy as np
import pytest

import addon_scenes as scenes
import exr


def render_passes(scene, path):
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    scene.cycles.pixel_filter_type = "BOX"
    scene.cycles.filter_width = 0.01  # sample (almost) exactly the pixel centre
    scene.cycles.seed = 0
    vl = scene.view_layers[0]
    vl.use_pass_z = True
    vl.use_pass_object_index = True
    s = scene.render.image_settings
    if hasattr(s, "media_type"):  # Blender 5.x splits the image type from the format
        s.media_type = "MULTI_LAYER_IMAGE"
    s.file_format = "OPEN_EXR_MULTILAYER"
    s.exr_codec = "NONE"
    s.color_depth = "32"
    scene.render.filepath = path
    scene.render.use_file_extension = False
    bpy.ops.render.render(write_still=True)
    channels = exr.read(path)
    depth = next(v for k, v in channels.items() if k.endswith("Depth.Z"))
    index = next(v for k, v in channels.items() if k.endswith(("IndexOB.X", "Object Index.X")))
    return depth[::-1], index[::-1]  # EXR rows run top-down; ours bottom-up


@pytest.mark.parametrize("kind", ["PERSP", "ORTHO"])
def test_depth_and_object_index_match_cycles(empty_scene, tmp_path, kind):
    scene = empty_scene
    g = scenes.grid(n=9)
    b = scenes.box()
    g.pass_index, b.pass_index = 1, 2
    cam = scenes.camera(location=(4.0, -3.5, 3.0), target=(0.0, 0.0, 0.3), lens=30.0)
    cam.data.type = kind
    cam.data.ortho_scale = 5.0
    cam.data.shift_x = 0.05
    r = scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = 101, 77, 40  # 40x30 after rounding
    # (pixel aspect != 1 makes Blender 5.0 fail to write multilayer EXR; test_camera_rays covers it)
    depth_c, index_c = render_passes(scene, str(tmp_path / "r.exr"))
    npz = str(tmp_path / "ours.npz")
    assert bpy.ops.sightline.cast_camera_rays(image_path=npz) == {"FINISHED"}
    ours = np.load(npz)
    depth, obj, names = ours["depth"], ours["object"], list(ours["objects"])
    assert depth.shape == depth_c.shape == (30, 40)
    pass_of = np.array([bpy.data.objects[n].pass_index for n in names])
    index = np.where(obj >= 0, pass_of[np.maximum(obj, 0)], 0)
    agree = index == np.rint(index_c)
    assert agree.mean() > 0.99, f"object index differs on {np.count_nonzero(~agree)} pixels"
    hit = (index > 0) & agree
    assert hit.mean() > 0.2
    np.testing.assert_allclose(depth[hit], depth_c[hit], rtol=2e-3)
    # the image in Blender holds the same data
    img = bpy.data.images["Sightline Camera"]
    px = np.empty(len(img.pixels), np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(30, 40, 4)
    np.testing.assert_allclose(px[..., 0][hit], depth[hit], rtol=1e-6)
    np.testing.assert_array_equal(px[..., 2] > 0.5, obj >= 0)
