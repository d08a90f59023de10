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


def test_each_receiver_has_its_own_shift_however_the_receivers_are_sliced(core):
    """rotations(count, seed, first) are rows first.. of one sequence: a bake that makes its
    rays slice by slice gives receiver i the shift it would get in one batch (an earlier form
    drew each slice from the sequence's start, so receiver i and i + slice shared a pattern)."""
    whole = core.sampling.rotations(5000, 3)
    parts = [core.sampling.rotations(stop - start, 3, start) for start, stop in ((0, 1024), (1024, 1025), (1025, 5000))]
    np.testing.assert_array_equal(np.concatenate(parts), whole)
    assert not np.array_equal(whole[:1024], whole[1024:2048])
    assert np.all((whole >= 0) & (whole < 1))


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


def _plain_shifted(pattern, shift):
    return np.mod(pattern[None, :, :] + shift[:, None, :], 1.0)


def _plain_square_to_disk(uv):
    a, b = 2.0 * uv[..., 0] - 1.0, 2.0 * uv[..., 1] - 1.0
    first = np.abs(a) > np.abs(b)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(first, a, b)
        phi = np.where(first, (np.pi / 4) * (b / a), (np.pi / 2) - (np.pi / 4) * (a / b))
    phi = np.where((a == 0) & (b == 0), 0.0, phi)
    return np.stack([r * np.cos(phi), r * np.sin(phi)], axis=-1)


def _plain_light_rays(light, p, samples, seed, sampling):
    """light_rays for a sized point light and an area light, as whole (V,S,3) array formulas."""
    m = np.asarray(light.matrix_world, np.float64)
    uv = _plain_shifted(sampling.stratified_square(samples, seed), sampling.rotations(len(p), seed))
    center, axis = m[:3, 3], m[:3, :3] @ np.array([0.0, 0.0, -1.0])
    if light.type == "POINT":
        to_center = center - p
        n = to_center / np.linalg.norm(to_center, axis=1, keepdims=True)
        helper = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
        t1 = np.cross(n, helper)
        t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
        t2 = np.cross(n, t1)
        disk = _plain_square_to_disk(uv) * light.radius
        return center + disk[..., :1] * t1[:, None, :] + disk[..., 1:2] * t2[:, None, :] - p[:, None, :], None
    local = _plain_square_to_disk(uv) * 0.5 if light.shape in ("DISK", "ELLIPSE") else uv - 0.5
    sy = light.size if light.shape in ("SQUARE", "DISK") else light.size_y
    v = len(p)
    pts = np.concatenate([local[..., :1] * light.size, local[..., 1:2] * sy, np.zeros((v, samples, 1)),
                          np.ones((v, samples, 1))], axis=-1)
    d = (pts @ m.T)[..., :3] - p[:, None, :]
    return d, np.einsum("vsk,k->vs", -d, axis) > 0


def test_fast_sample_forms_give_the_plain_formulas_values_bit_for_bit(core):
    """shifted, square_to_disk and light_rays work axis by axis and on whole arrays of one shape
    for speed; every value must still be the plain formula's, to the bit, so that a bake gives
    what it gave before (the shifts reach 2 - 2^-52, the disk's centre and diagonals included)."""
    s = core.sampling
    rng = np.random.default_rng(8)
    pattern, shift = rng.random((16, 2)), rng.random((5000, 2))
    pattern[0] = [0.0, 1.0 - 2.0 ** -53]
    shift[:3] = [[0.0, 0.0], [1.0 - 2.0 ** -53, 1.0 - 2.0 ** -53], [0.5, 0.25]]
    got = s.shifted(pattern, shift)
    assert got.dtype == np.float64 and got.shape == (5000, 16, 2)
    np.testing.assert_array_equal(got, _plain_shifted(pattern, shift))
    uv = np.concatenate([rng.random((4000, 2)), [[0.5, 0.5], [0.0, 0.0], [1.0, 1.0], [0.25, 0.75], [0.5, 0.9]]])
    with np.errstate(invalid="ignore"):
        np.testing.assert_array_equal(s.square_to_disk(uv[:, None, :]), _plain_square_to_disk(uv[:, None, :]))
    p = rng.uniform([-3, -3, -3], [3, 3, 8], size=(3000, 3))  # below and above the lights
    c, z = np.cos(0.4), np.cos(0.7)
    rot = np.array([[1, 0, 0], [0, c, -np.sin(0.4)], [0, np.sin(0.4), c]]) @ np.array(
        [[z, -np.sin(0.7), 0], [np.sin(0.7), z, 0], [0, 0, 1]])  # every row mixes the light's x and y
    lights = [core.lights.LightParams(type="POINT", matrix_world=matrix((1, 2, 5)), radius=0.3),
              core.lights.LightParams(type="AREA", matrix_world=matrix((0, 1, 4), (1.5, 2, 1), rot), shape="ELLIPSE",
                                      size=2.0, size_y=0.5),
              core.lights.LightParams(type="AREA", matrix_world=matrix((-1, 0, 3)), shape="SQUARE", size=1.0)]
    for light in lights:
        d, _, w = core.lights.light_rays(light, p, 16, seed=4)
        want_d, want_front = _plain_light_rays(light, p, 16, 4, s)
        np.testing.assert_array_equal(d, want_d)
        if want_front is not None:
            np.testing.assert_array_equal(w, want_front.astype(np.float64))
            assert 0 < w.mean() < 1  # both sides of the light are among the receivers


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
