# SPDX-License-Identifier: GPL-3.0-or-later
"""TA_B's packets of coherent rays (native/src/packet.h: eight lanes with AVX2, else four) must
give, bit for bit, what TA_B gives one ray at a time ("ta_b_single"): every lane keeps its own
exact TA_B state. These ray sets are built so that most groups meet the documented packet rule
(checked here with numpy), so the packet walk is what runs; the rest go by fours or one at a
time, and mixed batches must not care. The hard cases (origins exactly on split planes) are
also scored against the exact oracle. This process runs with the CPU's lane count; the whole
module runs again with four lanes forced (SIGHTLINE_PACKET_LANES=4) in a child process."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import nk_city
import nk_oracle
import nk_scenes
import sightline_kd as sk

F32 = np.float32


def packet_groups(O, D, tree, width=4):
    """Which groups of `width` consecutive rays meet the packet rule of native/src/packet.h:
    no zero direction component, one sign per axis, one dominant axis, and origins within 1/8
    of the scene's largest extent of each other on every axis."""
    n = len(O) // width * width
    O4, D4 = O[:n].reshape(-1, width, 3), D[:n].reshape(-1, width, 3)
    st = tree.stats
    spread = F32(max(np.subtract(st["bounds_max"], st["bounds_min"], dtype=F32))) / F32(8)
    nonzero = (D4 != 0).all(axis=(1, 2))
    same_sign = ((D4 > 0) == (D4[:, :1] > 0)).all(axis=(1, 2))
    a = np.abs(D4)
    kz = np.where(a[..., 0] > a[..., 1], np.where(a[..., 0] > a[..., 2], 0, 2), np.where(a[..., 1] > a[..., 2], 1, 2))
    same_axis = (kz == kz[:, :1]).all(axis=1)
    close = (np.abs(O4 - O4[:, :1]) <= spread).all(axis=(1, 2))
    return nonzero & same_sign & same_axis & close


def assert_same_as_single(tree, O, D, tmin=0.0, tmax=np.inf, threads=1):
    packed = tree.intersect(O, D, tmin=tmin, tmax=tmax, algorithm="ta_b", threads=threads)
    single = tree.intersect(O, D, tmin=tmin, tmax=tmax, algorithm="ta_b_single", threads=1)
    for name in ("t", "prim", "u", "v"):
        a, b = getattr(packed, name), getattr(single, name)
        assert a.tobytes() == b.tobytes(), f"{name} differs on {int((a != b).sum())} rays"
    occ_p = tree.occluded(O, D, tmin=tmin, tmax=tmax, algorithm="ta_b", threads=threads)
    occ_s = tree.occluded(O, D, tmin=tmin, tmax=tmax, algorithm="ta_b_single", threads=1)
    assert np.array_equal(occ_p, occ_s), f"occluded differs on {int((occ_p != occ_s).sum())} rays"
    return packed, occ_p


def camera_sets():
    sphere = nk_scenes.uv_sphere(48, 96)
    torus = nk_scenes.torus(64, 32)
    city = nk_scenes.boxes_mesh(nk_scenes.box_city_boxes(8))
    soup = nk_scenes.random_soup(20000, seed=3, size=0.05)
    yield "sphere", sphere, (0.3, -3.0, 0.4), (0, 0, 0)
    # The eye in the sphere's symmetry planes x = 0 and z = 0, which the builder splits at.
    yield "sphere_eye_in_planes", sphere, (0.0, -3.0, 0.0), (0, 0, 0)
    yield "torus", torus, (0.5, -2.5, 1.5), (0, 0, 0)
    # The eye on the city's ground plane and on a half-unit grid of building faces.
    yield "city_eye_on_ground", city, (-2.0, -2.0, 0.0), (4.0, 4.0, 1.0)
    yield "city", city, (-3.0, -2.5, 6.0), (4.0, 4.0, 0.0)
    yield "soup", soup, (0.5, -1.5, 0.5), (0.5, 0.5, 0.5)


# Both ways of finding t (the build option precise_t): the packets' lanes repeat each.
PRECISE_T = pytest.mark.parametrize("precise_t", [True, False], ids=["precise_t", "fast_t"])


@PRECISE_T
@pytest.mark.parametrize("name, mesh, eye, target", list(camera_sets()), ids=lambda v: v if isinstance(v, str) else "")
def test_camera_packets_equal_single_rays(name, mesh, eye, target, precise_t):
    V, T = mesh
    tree = sk.KDTree(V, T, precise_t=precise_t)
    O, D = nk_scenes.camera_rays(96, 72, eye, target)
    groups = packet_groups(O, D, tree, sk.packet_lanes())
    assert groups.mean() > 0.8, f"only {groups.mean():.0%} of the groups would be packets"
    hits, occ = assert_same_as_single(tree, O, D)
    assert 0.05 < hits.hit.mean() < 1.0 and np.array_equal(occ, hits.hit)
    # Bounded segments end inside leaves; a shrinking tmax per lane must not leak between lanes.
    tmax = np.random.default_rng(5).uniform(0.5, 4.0, len(O)).astype(F32)
    assert_same_as_single(tree, O, D, tmin=1e-3, tmax=tmax)


def ground_receivers(count):
    """A count x count grid of receivers lying exactly in the city's ground plane z = 0 (a
    split plane), in row order like a bake's."""
    xs = np.linspace(-0.9, 8.9, count, dtype=F32)
    gx, gy = np.meshgrid(xs, xs)
    return np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size, F32)]).astype(F32)


def assert_exact_shadows_equal_to_single(tree, boxes, O, D, tmin=1e-4):
    """Shadow segments [tmin, 1] over the city: packets equal to single rays, and both hit or
    miss exactly as the rational oracle says. Returns the oracle's answers."""
    hits, occ = assert_same_as_single(tree, O, D, tmin=tmin, tmax=1.0)
    truth, _ = nk_oracle.segment_meets_boxes(O, D, tmin, 1.0, boxes)
    assert int((occ != truth).sum()) == 0 and int((hits.hit != truth).sum()) == 0
    return truth


@PRECISE_T
def test_bake_grid_from_split_planes_is_exact_and_equal(precise_t):
    """Receivers on a regular grid lying exactly in the city's ground plane (a split plane),
    in row order like a bake, with shadow segments to one light: exact against the rational
    oracle, and equal to single rays."""
    boxes, V, T = nk_city.city()
    tree = sk.KDTree(V, T, precise_t=precise_t)
    O = ground_receivers(121)
    light = np.array([3.3, 5.1, 12.0], F32)
    D = (light - O).astype(F32)
    groups = packet_groups(O, D, tree)
    assert groups.mean() > 0.9
    truth = assert_exact_shadows_equal_to_single(tree, boxes, O, D)
    assert 0.05 < truth.mean() < 0.95


def test_walls_grid_from_split_planes_is_exact_and_equal():
    """Receivers on a grid on one building's wall (an x face, a split plane), to one light."""
    boxes, V, T = nk_city.city()
    tree = sk.KDTree(V, T)
    lo, hi = boxes[1, 0], boxes[1, 1]
    ys = np.linspace(lo[1], hi[1], 40, dtype=F32)
    zs = np.linspace(0.0, hi[2], 40, dtype=F32)
    gy, gz = np.meshgrid(ys, zs)
    O = np.column_stack([np.full(gy.size, lo[0], F32), gy.ravel(), gz.ravel()]).astype(F32)
    light = np.array([lo[0] - 6.0, 0.5 * (lo[1] + hi[1]) + 2.0, 9.0], F32)
    D = (light - O).astype(F32)
    assert packet_groups(O, D, tree).mean() > 0.5
    assert_exact_shadows_equal_to_single(tree, boxes, O, D)


@PRECISE_T
def test_lanes_parting_ways_go_on_alone_and_stay_exact(precise_t):
    """Area-light shadow segments from receivers in the city's ground plane (a split plane),
    each to its own random point on the light: the lanes of a packet part ways at every
    building's edge, so many subtrees are entered by one lane only, which then walks on by
    itself (packet.h, walk_lane_alone). Exact against the rational oracle, and equal to single
    rays, closest hits with their t, u and v included."""
    boxes, V, T = nk_city.city()
    tree = sk.KDTree(V, T, precise_t=precise_t)
    O = ground_receivers(96)
    rng = np.random.default_rng(21)
    light = np.array([3.3, 5.1, 12.0], F32) + np.column_stack(
        [rng.uniform(-0.9, 0.9, len(O)), rng.uniform(-0.9, 0.9, len(O)), np.zeros(len(O))]).astype(F32)
    D = (light - O).astype(F32)
    # Receivers below the light's middle see it on both sides of x or y: those groups are no packet.
    assert packet_groups(O, D, tree, sk.packet_lanes()).mean() > 0.5
    truth = assert_exact_shadows_equal_to_single(tree, boxes, O, D)
    assert 0.05 < truth.mean() < 0.95
    # Segments that end short of the light, each at its own length, on two threads.
    tmax = rng.uniform(0.05, 1.0, len(O)).astype(F32)
    assert_same_as_single(tree, O, D, tmin=1e-4, tmax=tmax, threads=2)


def test_mixed_groups_fall_back_without_changing_answers():
    """Invalid rays, zero direction components, a flipped sign and a far origin inside groups
    of otherwise coherent camera rays: those groups go one ray at a time, the rest as packets,
    and every answer is still the single-ray one, with any thread count."""
    V, T = nk_scenes.uv_sphere(48, 96)
    tree = sk.KDTree(V, T)
    O, D = nk_scenes.camera_rays(64, 48, (0.3, -3.0, 0.4), (0, 0, 0))
    rng = np.random.default_rng(9)
    picks = rng.choice(len(O), 200, replace=False)
    kinds = np.arange(len(picks)) % 5
    D[picks[kinds == 0]] = np.nan
    D[picks[kinds == 1], 0] = F32(-0.0)
    D[picks[kinds == 2], 2] *= F32(-1.0)
    O[picks[kinds == 3]] += F32(0.5)
    D[picks[kinds == 4]] = 0.0
    groups = packet_groups(O, D, tree, sk.packet_lanes())
    assert 0.3 < groups.mean() < 1.0
    for threads in (1, 2):
        hits, _ = assert_same_as_single(tree, O, D, threads=threads)
        assert not hits.hit[picks[kinds == 0]].any() and not hits.hit[picks[kinds == 4]].any()


def test_camera_packets_against_the_float64_oracle():
    """The packet answers themselves, not only their equality: brute force in float64."""
    V, T = nk_scenes.torus(48, 24)
    tree = sk.KDTree(V, T)
    O, D = nk_scenes.camera_rays(48, 36, (0.5, -2.5, 1.5), (0, 0, 0))
    assert packet_groups(O, D, tree).mean() > 0.9
    hits = tree.intersect(O, D)
    assert 0.2 < hits.hit.mean() < 0.9
    nk_oracle.check_against_oracle(V, T, O, D, hits)


def cpu_has_avx2():
    try:
        return any(line.startswith("flags") and " avx2" in line for line in open("/proc/cpuinfo"))
    except OSError:
        return False


def test_packet_lanes_follow_the_cpu():
    """Eight lanes exactly where the CPU has AVX2 (x86-64 Linux), unless four are asked for."""
    forced = os.environ.get("SIGHTLINE_PACKET_LANES") == "4"
    expected = 8 if (cpu_has_avx2() and sys.platform == "linux" and not forced) else 4
    assert sk.packet_lanes() == expected


def test_eight_ray_groups_that_are_no_packet_go_by_fours():
    """Groups of eight whose two halves differ (one half's rays head the other way on x) are no
    eight-lane packet; each half is still a four-lane packet, and the answers stay the same."""
    V, T = nk_scenes.uv_sphere(48, 96)
    tree = sk.KDTree(V, T)
    O, D = nk_scenes.camera_rays(64, 48, (0.3, -3.0, 0.4), (0, 0, 0))
    D = D.reshape(-1, 8, 3).copy()
    D[1::2, 4:, 0] = np.where(D[1::2, 4:, 0] == 0, F32(1e-3), D[1::2, 4:, 0])
    D[1::2, 4:, 0] = -np.abs(D[1::2, 4:, 0]) * np.sign(D[1::2, :1, 0])
    D = D.reshape(-1, 3)
    eights = packet_groups(O, D, tree, 8)
    fours = packet_groups(O, D, tree, 4)
    assert eights[1::2].sum() == 0 and fours.mean() > 0.8
    assert_same_as_single(tree, O, D)


@pytest.mark.skipif(os.environ.get("SIGHTLINE_PACKET_LANES") == "4", reason="this is the four-lane run itself")
def test_whole_module_with_four_lanes_forced():
    """Every test above again, in a child process with SIGHTLINE_PACKET_LANES=4: on an AVX2 CPU
    the four-lane packets would otherwise run only for groups that fail as eight."""
    env = dict(os.environ, SIGHTLINE_PACKET_LANES="4")
    here = Path(__file__)
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(here)],
                         cwd=here.parents[2], env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
    assert " passed" in run.stdout and " failed" not in run.stdout
