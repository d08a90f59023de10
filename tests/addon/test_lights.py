# SPDX-License-Identifier: GPL-3.0-or-later
"""Light samples: stratified and seeded, and shaped like Blender's lights."""
import bpy
import numpy as np
import pytest

import addon_scenes as scenes


def matrix(location=(0, 0, 0), scale=(1, 1, 1), rotation=None):
    m = np.eye(4)
    m[:3, :3] = (rotation if rotation is not None else np.eye(3)) * np.asarray(scale)
    m[:3, 3] = location
    return m


@pytest.mark.parametrize("count", [16, 10])
def test_stratified_pattern_is_seeded_and_one_per_stratum(core, count):
    s = core.sampling
    a, b, c = s.stratified_square(count, 3), s.stratified_square(count, 3), s.stratified_square(count, 4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.all((a >= 0) & (a < 1))
    k = int(round(np.sqrt(count)))
    if k * k == count:
        cells = np.floor(a[:, 0] * k) + k * np.floor(a[:, 1] * k)
        assert len(np.unique(cells)) == count
    else:
        assert len(np.unique(np.floor(a[:, 0] * count))) == count
        assert len(np.unique(np.floor(a[:, 1] * count))) == count


def test_point_light_samples_a_disk_facing_the_receiver(core):
    L = core.lights.LightParams(type="POINT", matrix_world=matrix((1, 2, 5)), radius=0.5)
    p = np.array([[0.0, 0, 0], [3, -1, 1]])
    d, tmax, w = core.lights.light_rays(L, p, 16, seed=1)
    assert d.shape == (2, 16, 3) and np.all(tmax == 1) and np.all(w == 1)
    targets = p[:, None, :] + d
    off = targets - np.array([1, 2, 5])
    axis = (np.array([1, 2, 5]) - p) / np.linalg.norm(np.array([1, 2, 5]) - p, axis=1, keepdims=True)
    assert np.all(np.linalg.norm(off, axis=2) <= 0.5 + 1e-12)
    np.testing.assert_allclose(np.einsum("vsk,vk->vs", off, axis), 0, atol=1e-12)
    assert np.linalg.norm(off, axis=2).max() > 0.3  # the disk is covered, not a point
    L0 = core.lights.LightParams(type="POINT", matrix_world=matrix((1, 2, 5)), radius=0.0)
    d0, _, _ = core.lights.light_rays(L0, p, 4)
    np.testing.assert_allclose(p[:, None, :] + d0, np.broadcast_to([1, 2, 5], (2, 4, 3)))


def test_spot_cone_and_blend(core):
    # spot at the origin pointing down -Z, 60 degree cone, blend 0.5
    L = core.lights.LightParams(type="SPOT", matrix_world=matrix(), radius=0.0, spot_size=np.radians(60),
                                spot_blend=0.5)
    angles = np.radians([0, 10, 25, 29, 31, 60])
    p = np.stack([np.sin(angles), np.zeros(6), -np.cos(angles)], axis=1) * 3
    _, _, w = core.lights.light_rays(L, p, 1)
    w = w[:, 0]
    assert w[0] == 1.0 and w[1] == 1.0          # inside, before the blend band
    assert 0 < w[3] < w[2] < 1.0                  # fading in the band
    assert w[4] == 0.0 and w[5] == 0.0            # outside the cone


def test_sun_directions_fill_the_angular_diameter(core):
    rot = np.eye(3)
    L = core.lights.LightParams(type="SUN", matrix_world=matrix(rotation=rot), angle=np.radians(10))
    d, tmax, w = core.lights.light_rays(L, np.zeros((3, 3)), 64, seed=2)
    assert np.all(np.isinf(tmax)) and np.all(w == 1)
    np.testing.assert_allclose(np.linalg.norm(d, axis=2), 1.0)
    cos = d[..., 2]  # the sun shines down -Z, so towards it is +Z
    assert cos.min() >= np.cos(np.radians(5)) - 1e-12
    assert cos.min() < np.cos(np.radians(4))


@pytest.mark.parametrize("shape,size,size_y,half", [
    ("SQUARE", 2.0, 9.0, (1.0, 1.0)), ("RECTANGLE", 2.0, 1.0, (1.0, 0.5)),
    ("DISK", 2.0, 9.0, None), ("ELLIPSE", 2.0, 1.0, None)])
def test_area_light_shapes_scale_and_one_side(core, shape, size, size_y, half):
    m = matrix((0, 0, 4), scale=(1.5, 2.0, 1.0))
    L = core.lights.LightParams(type="AREA", matrix_world=m, shape=shape, size=size, size_y=size_y)
    p = np.array([[0.2, 0.1, 0.0], [0.0, 0.0, 8.0]])  # below (lit side) and above (behind)
    d, tmax, w = core.lights.light_rays(L, p, 64, seed=5)
    assert np.all(w[0] == 1) and np.all(w[1] == 0)
    local = (p[0] + d[0]) - [0, 0, 4]
    np.testing.assert_allclose(local[:, 2], 0, atol=1e-12)
    lx, ly = local[:, 0] / 1.5, local[:, 1] / 2.0  # undo the object scale
    hx, hy = size / 2, (size if shape in ("SQUARE", "DISK") else size_y) / 2
    if half is not None:
        assert np.all(np.abs(lx) <= hx + 1e-12) and np.all(np.abs(ly) <= hy + 1e-12)
        assert np.abs(lx).max() > 0.8 * hx and np.abs(ly).max() > 0.8 * hy
    else:
        r = (lx / hx) ** 2 + (ly / hy) ** 2
        assert r.max() <= 1 + 1e-9 and r.max() > 0.7


def test_scene_lights_skip_hidden_and_shadowless_with_reasons(ext, empty_scene):
    import importlib
    from addon_env import MODULE
    sl = importlib.import_module(MODULE + ".addon.scene_lights")
    a = scenes.point_light("A", radius=0.1)
    b = scenes.point_light("B")
    c = scenes.point_light("C")
    sun = scenes.point_light("Sun", kind="SUN")
    b.hide_render = True
    c.data.use_shadow = False
    sun.data.angle = 0.1
    depsgraph = bpy.context.evaluated_depsgraph_get()
    lights, skipped = sl.shadow_lights(bpy.context, depsgraph)
    assert sorted(x.name for x in lights) == ["A", "Sun"]
    assert skipped["B"] == "hidden for render" and skipped["C"] == "use_shadow is off"
    assert next(x for x in lights if x.name == "A").radius == pytest.approx(0.1)
    scenes.select_only(sun)
    lights, skipped = sl.shadow_lights(bpy.context, depsgraph, selected_only=True)
    assert [x.name for x in lights] == ["Sun"] and skipped["A"] == "not selected"


def test_two_lights_average(empty_scene):
    g = scenes.grid(n=11)
    scenes.box(lo=(-3, -3, 0.5), hi=(3, 3, 0.6))        # a roof over the whole grid
    scenes.point_light("Above", location=(0, 0, 4))      # blocked by the roof
    scenes.point_light("Below", location=(0, 0, -4))     # free
    scenes.select_only(g)
    bpy.ops.sightline.bake_light_visibility(samples=1)
    np.testing.assert_array_equal(scenes.color_values(g, "LightVisibility")[:, 0], 0.5)


def test_soft_shadow_has_a_penumbra(empty_scene):
    g = scenes.grid(n=41)
    scenes.box()
    scenes.point_light(location=(0.3, 0.2, 4.0), radius=0.6)
    scenes.select_only(g)
    bpy.ops.sightline.bake_light_visibility(samples=16)
    v = scenes.color_values(g, "LightVisibility")[:, 0]
    assert v.min() == 0.0 and v.max() == 1.0
    partial = (v > 0) & (v < 1)
    assert partial.sum() > 20
    np.testing.assert_allclose(v * 16, np.round(v * 16), atol=1e-5)  # multiples of 1/samples
