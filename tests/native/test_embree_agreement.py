# SPDX-License-Identifier: GPL-3.0-or-later
"""Agreement with embreex (Intel Embree, robust mode) on random and camera-like rays.

Hit/miss may differ on at most 1e-5 of the rays, and where they differ the float64 oracle
must side with us; t may differ by 1e-4 of the scene diagonal; prim only at ties."""
import numpy as np
import pytest

import nk_oracle
import nk_scenes

RANDOM_RAYS = 200_000
MAX_DISAGREEMENT = 1e-5


def camera_for(scene):
    lo, hi = scene.V.min(0).astype(np.float64), scene.V.max(0).astype(np.float64)
    center, ext = (lo + hi) / 2, hi - lo
    eye = center + ext * np.array([-0.9, -1.3, 0.8])
    return nk_scenes.camera_rays(320, 240, eye, center)


def rays_for(scene, kind):
    if kind == "camera":
        return camera_for(scene)
    return nk_scenes.random_rays(RANDOM_RAYS, scene.V.min(0), scene.V.max(0), seed=11)


def check_disagreements(scene, O, D, ours_hit, idx, tmax=np.inf):
    """Rays where we and embreex disagree on hit/miss: the float64 oracle must side with us."""
    if len(idx) == 0:
        return
    tmax = np.broadcast_to(np.asarray(tmax, np.float64), (len(O),))[idx]
    t64, _, ambiguous = nk_oracle.brute_force(scene.V, scene.T, O[idx], D[idx], 0.0, tmax)
    wrong = (np.isfinite(t64) != ours_hit[idx]) & ~ambiguous
    print(f"{scene.name}: {len(idx)} disagreements with embreex; oracle sides with embreex on {wrong.sum()}, "
          f"ambiguous {ambiguous.sum()}")
    assert not wrong.any(), f"oracle disagrees with us on rays {idx[wrong].tolist()}"


@pytest.mark.parametrize("kind", ["random", "camera"])
def test_closest_hit_matches_embreex(scene, kind):
    O, D = rays_for(scene, kind)
    ours = scene.tree.intersect(O, D)
    et, ep, eu, ev = nk_oracle.embree_intersect(scene.embree, O, D)
    hit, ehit = ours.prim >= 0, ep >= 0
    assert hit.sum() > len(O) // 50, "too few hits for a meaningful comparison"
    idx = np.nonzero(hit != ehit)[0]
    print(f"{scene.name} {kind}: {len(O)} rays, {hit.mean():.1%} hit, {len(idx)} hit/miss disagreements")
    assert len(idx) <= MAX_DISAGREEMENT * len(O), f"{len(idx)} of {len(O)} rays disagree on hit/miss"
    check_disagreements(scene, O, D, hit, idx)

    both = hit & ehit
    tol = 1e-4 * scene.diagonal
    dt = np.abs(ours.t[both].astype(np.float64) - et[both])
    print(f"  max |t - t_embree| / diagonal = {dt.max() / scene.diagonal:.2e}, prim differs on "
          f"{int((both & (ours.prim != ep)).sum())}")
    assert dt.max() <= tol, f"max |t - t_embree| = {dt.max()} > {tol}"

    # Different triangles only at ties: both at the same float64 distance along the ray.
    diff = np.nonzero(both & (ours.prim != ep))[0]
    if len(diff):
        t_a = nk_oracle.t_of(scene.V, scene.T, O[diff], D[diff], ours.prim[diff])
        t_b = nk_oracle.t_of(scene.V, scene.T, O[diff], D[diff], ep[diff])
        assert np.all(np.abs(t_a - t_b) <= tol), "prim differs from embreex away from a tie"
    same = both & (ours.prim == ep)
    assert np.abs(ours.u[same] - eu[same]).max() < 1e-3
    assert np.abs(ours.v[same] - ev[same]).max() < 1e-3


def test_occluded_matches_embreex(scene):
    O, D = nk_scenes.random_rays(RANDOM_RAYS, scene.V.min(0), scene.V.max(0), seed=12)
    tmax = np.random.default_rng(5).random(len(O)).astype(np.float32) * 1.5
    ours = scene.tree.occluded(O, D, tmax=tmax)
    theirs = nk_oracle.embree_occluded(scene.embree, O, D, tmax)
    assert 0 < ours.sum() < len(O)
    idx = np.nonzero(ours != theirs)[0]
    print(f"{scene.name} occluded: {len(O)} rays, {ours.mean():.1%} occluded, {len(idx)} disagreements")
    assert len(idx) <= MAX_DISAGREEMENT * len(O), f"{len(idx)} of {len(O)} rays disagree on occlusion"
    check_disagreements(scene, O, D, ours, idx, tmax)


def test_occluded_agrees_with_intersect(scene, algorithm):
    O, D = nk_scenes.random_rays(50_000, scene.V.min(0), scene.V.max(0), seed=13)
    tmax = np.random.default_rng(6).random(len(O)).astype(np.float32)
    hits = scene.tree.intersect(O, D, tmax=tmax, algorithm=algorithm)
    occ = scene.tree.occluded(O, D, tmax=tmax, algorithm=algorithm)
    assert np.array_equal(occ, hits.prim >= 0)
    assert np.all(hits.t[hits.prim >= 0] <= tmax[hits.prim >= 0])


def surface_shadow_rays(scene, n, seed, ulps):
    """Segments from points on random triangles to one light above the scene, in random order
    (the library sorts them into packets). Each origin moves `ulps` float steps along the
    triangle's normal toward the light (0: on the surface as float32 rounds it; negative: just
    behind it), so the ray's own triangle lies within rounding of t = 0."""
    rng = np.random.default_rng(seed)
    tri = rng.integers(0, len(scene.T), n)
    a, b, c = (scene.V[scene.T[tri, k]].astype(np.float64) for k in range(3))
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)
    P = ((1 - s)[:, None] * a + (s * (1 - r2))[:, None] * b + (s * r2)[:, None] * c).astype(np.float32)
    lo, hi = scene.V.min(0), scene.V.max(0)
    light = ((lo + hi) / 2 + np.array([0.3, -0.2, 1.5]) * (hi - lo)).astype(np.float32)
    normal = np.cross(b - a, c - a)
    normal *= np.sign(np.einsum("ij,ij->i", normal, light - P))[:, None]  # toward the light
    step = np.sign(normal) * np.sign(ulps)
    toward = np.where(step > 0, np.inf, np.where(step < 0, -np.inf, P)).astype(np.float32)
    O = P.copy()
    for _ in range(abs(ulps)):
        O = np.nextafter(O, toward)
    return O, (light - O).astype(np.float32)


@pytest.mark.parametrize("ulps", [4, 1, 0, -1])
@pytest.mark.parametrize("tmin", [0.0, 1e-6, -1e-3])
def test_shadow_rays_from_surfaces_agree_with_intersect(scene, algorithm, ulps, tmin):
    """An any-hit test may decide a shadow ray's t from a float plane with an error bound
    (triangle.h, quick_t_verdict), a closest-hit test never does: the two must still give the
    same answer where the ray's own triangle sits within rounding of t = 0, and for every tmin."""
    O, D = surface_shadow_rays(scene, 20_000, seed=21, ulps=ulps)
    algorithms = [algorithm] + (["ta_b_single"] if algorithm == "ta_b" else [])
    for alg in algorithms:
        hits = scene.tree.intersect(O, D, tmin=tmin, tmax=1.0, algorithm=alg)
        occ = scene.tree.occluded(O, D, tmin=tmin, tmax=1.0, algorithm=alg)
        assert np.array_equal(occ, hits.prim >= 0), f"{alg}: {int((occ != (hits.prim >= 0)).sum())} rays differ"
        # The rays exercise t near 0: with tmin < 0 the ray's own triangle, on the origin or a float step
        # ahead, lies in [tmin, 1] (a point rounded off a far-off curved surface may miss it; TA_A
        # also leaks through the box city's floor, its known failure on split planes).
        if tmin < 0 and ulps <= 0 and alg != "ta_a":
            assert occ.mean() > 0.9, f"{alg}: only {occ.mean():.1%} of the rays hit, their own triangle at t ~ 0"
