# SPDX-License-Identifier: GPL-3.0-or-later
"""Watertightness: rays aimed exactly at the vertices and edge midpoints of closed meshes,
from inside and from outside, near the origin and 1e4 away. Every ray must hit; a miss is a
leak. TA_B must leak nothing; embreex's leaks on the same rays are printed for the report."""
import numpy as np
import pytest

import nk_leaks
import nk_oracle
import sightline_kd as sk

OFFSETS = {"origin": (0.0, 0.0, 0.0), "far": (1e4, -1e4, 1e4)}
MESHES = {name: (V, T, inside) for name, V, T, inside in nk_leaks.closed_meshes()}

TA_A_REASON = ("TA_A decides near/far from the rounded plane distance t; a ray through a vertex "
               "lying on a split plane can skip the only child whose triangle the watertight test "
               "accepts, and an inside origin on a symmetry plane is sent to the far child only")
# (mesh, on_planes) where TA_A leaks (measured; strict so the claim stays true).
TA_A_LEAKS = {("sphere", False), ("sphere", True), ("torus", False), ("torus", True)}


def cases():
    for mesh in MESHES:
        for on_planes in (False, True):
            for off in OFFSETS:
                for alg in ("ta_b", "ta_a"):
                    marks = []
                    if alg == "ta_a" and (mesh, on_planes) in TA_A_LEAKS:
                        marks = [pytest.mark.xfail(strict=True, reason=TA_A_REASON)]
                    origin = "centre_on_planes" if on_planes else "centre_nudged"
                    yield pytest.param(mesh, on_planes, off, alg, marks=marks, id=f"{mesh}-{origin}-{off}-{alg}")


@pytest.mark.parametrize("mesh, on_planes, offset, algorithm", list(cases()))
def test_no_leaks_through_vertices_and_edge_midpoints(mesh, on_planes, offset, algorithm):
    V, T, inside = MESHES[mesh]
    Vs, O, D, n_in = nk_leaks.leak_rays(V, T, inside, OFFSETS[offset], on_planes=on_planes)
    tree = sk.KDTree(Vs, T)
    hits = tree.intersect(O, D, algorithm=algorithm)
    occ = tree.occluded(O, D, algorithm=algorithm)
    leaks = ~hits.hit
    print(f"{mesh} {offset} on_planes={on_planes} {algorithm}: {len(O)} rays, leaks {int(leaks.sum())} "
          f"(inside {int(leaks[:n_in].sum())}, outside {int(leaks[n_in:].sum())}), "
          f"occluded misses {int((~occ).sum())}")
    assert leaks.sum() == 0, f"{int(leaks.sum())} leaks, first rays {np.nonzero(leaks)[0][:5].tolist()}"
    assert occ.all()
    # Rays from inside reach the surface at the target (t = 1) or before it (non-convex torus).
    assert np.all(hits.t[:n_in] <= 1 + 1e-4)


@pytest.mark.parametrize("offset", list(OFFSETS))
def test_embreex_leaks_are_reported(offset):
    """Not asserted: embreex's count is a figure for the report (printed with -s)."""
    for mesh, (V, T, inside) in MESHES.items():
        for on_planes in (False, True):
            Vs, O, D, _ = nk_leaks.leak_rays(V, T, inside, OFFSETS[offset], on_planes=on_planes)
            _, prim, _, _ = nk_oracle.embree_intersect(nk_oracle.embree_scene(Vs, T), O, D)
            print(f"embreex {mesh} {offset} on_planes={on_planes}: {int((prim < 0).sum())} leaks of {len(O)}")
            assert len(prim) == len(O)
