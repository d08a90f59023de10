# SPDX-License-Identifier: GPL-3.0-or-later
"""Shadow rays that start exactly on split planes: the floor, walls and roofs of an
axis-aligned box city, with direction components +0.0 / -0.0 and rays lying inside the
planes, checked against an exact (rational) oracle. TA_B must get every ray right. TA_A is
the classic rule, deliberately unrepaired: where it reliably fails the test is a strict
xfail, and the same rays pass for TA_B."""
import numpy as np
import pytest

import nk_city
import nk_oracle
import sightline_kd as sk

TMIN = 1e-4  # shadow rays never rely on t == tmin self hits

TA_A_REASON = ("TA_A (Sung-Shirley, pbrt tie rule) sends a ray whose origin lies in a split plane "
               "only to the far child: t = 0 < t_entry = tmin, so the near side is never visited")
# Families where TA_A gives wrong answers (measured; strict so the claim stays true).
TA_A_FAILS = {"floor", "walls", "floor_zero+", "floor_zero-", "walls_zero+", "walls_zero-"}


@pytest.fixture(scope="module")
def city():
    boxes, V, T = nk_city.city()
    return boxes, V, T, sk.KDTree(V, T)


def cases():
    for fam in nk_city.FAMILIES:
        for alg in ("ta_b", "ta_a"):
            marks = [pytest.mark.xfail(strict=True, reason=TA_A_REASON)] if alg == "ta_a" and fam in TA_A_FAILS else []
            yield pytest.param(fam, alg, marks=marks, id=f"{fam}-{alg}")


@pytest.mark.parametrize("fam, algorithm", list(cases()))
def test_shadow_rays_from_split_planes_are_exact(city, fam, algorithm):
    boxes, V, T, tree = city
    O, D, tmax = nk_city.family(fam, boxes)
    truth, rational = nk_oracle.segment_meets_boxes(O, D, TMIN, tmax, nk_city.oracle_boxes(boxes, fam))
    assert 0.05 < truth.mean() <= 1.0
    occ = tree.occluded(O, D, tmin=TMIN, tmax=tmax, algorithm=algorithm)
    hits = tree.intersect(O, D, tmin=TMIN, tmax=tmax, algorithm=algorithm)
    wrong_occ, wrong_hit = int((occ != truth).sum()), int((hits.hit != truth).sum())
    print(f"{fam} {algorithm}: {len(O)} rays, {truth.mean():.1%} occluded, wrong occluded {wrong_occ}, "
          f"wrong intersect {wrong_hit} (rational checks {rational})")
    assert wrong_occ == 0 and wrong_hit == 0


@pytest.mark.parametrize("algorithm", [
    "ta_b", pytest.param("ta_a", marks=pytest.mark.xfail(strict=True, reason=TA_A_REASON))])
def test_floor_shadow_ray_distances_are_exact(city, algorithm):
    """t is where the segment first enters a building (rays whose segment starts inside one,
    t_entry == tmin, are left out: their hit is an exit)."""
    boxes, V, T, tree = city
    O, D, tmax = nk_city.family("floor", boxes, n=20000, seed=3)
    t_true = nk_oracle.first_box_entry(O, D, TMIN, tmax, boxes[1:])
    keep = t_true > TMIN
    O, D, t_true = O[keep], D[keep], t_true[keep]
    hits = tree.intersect(O, D, tmin=TMIN, tmax=tmax, algorithm=algorithm)
    assert np.array_equal(hits.hit, np.isfinite(t_true))
    k = hits.hit
    assert k.sum() > 1000
    assert np.allclose(hits.t[k], t_true[k], rtol=1e-5, atol=1e-6)


def test_embreex_on_split_plane_rays_is_reported(city):
    """Embree (tnear fixed at 0, so origins moved by tmin) on the same rays: printed for the
    report, asserted only to have run."""
    boxes, V, T, _ = city
    scene = nk_oracle.embree_scene(V, T)
    for fam in nk_city.FAMILIES:
        O, D, tmax = nk_city.family(fam, boxes)
        truth, _ = nk_oracle.segment_meets_boxes(O, D, TMIN, tmax, nk_city.oracle_boxes(boxes, fam))
        theirs = nk_oracle.embree_occluded(scene, (O + TMIN * D).astype(np.float32), D,
                                           np.float32(tmax - TMIN) if np.isfinite(tmax) else np.inf)
        print(f"embreex {fam}: {int((theirs != truth).sum())} of {len(O)} wrong")
        assert len(theirs) == len(O)
