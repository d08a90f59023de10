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

ORIGIN_IN_PLANE = ("TA_A (pbrt tie rule, unrepaired): an inside origin on the mesh's symmetry plane lies "
                   "in a split plane, gets t = +-0 < t_entry and is sent to the far child only")
FAR_ROUNDING = ("TA_A 1e4 from the origin: plane distances t = (s - o) / d round by more than the "
                "spacing of the splits around a vertex, and the child holding the accepting triangle "
                "is skipped")
VERTEX_ON_PLANE = ("TA_A picks children by the rounded plane distance t; a ray through a vertex that "
                   "lies on a split plane is sent to one child, and the only triangle the watertight "
                   "test accepts there touches the plane from the other side, so it is referenced in "
                   "the other child only (the build references touching triangles on one side)")
# Where TA_A leaks on current main (measured; strict so the claim stays true). Which rays fail
# depends on where the build puts its planes, so a change to the build can move these.


def ta_a_reason(on_planes, offset):
    if on_planes:
        return ORIGIN_IN_PLANE
    return FAR_ROUNDING if offset == "far" else VERTEX_ON_PLANE


def cases():
    for mesh in MESHES:
        for on_planes in (False, True):
            for off in OFFSETS:
                for alg in ("ta_b", "ta_a"):
                    marks = []
                    reason = ta_a_reason(on_planes, off)
                    # TA_A happens to pass every case of the box city: its tree has no split
                    # where these rays would cross one badly (measured since the empty bonus
                    # went to real cuts only; before, three of the four cases leaked). Nor does
                    # it leak through the torus's vertices from a nudged centre near the origin
                    # since the tree prices duplicated triangles (duplicate_cost): no split lies
                    # on a vertex those rays aim at. The other cases still show each failure.
                    ta_a_clean = mesh == "boxes" or (mesh == "torus" and not on_planes and off == "origin")
                    if alg == "ta_a" and not ta_a_clean and reason:
                        marks = [pytest.mark.xfail(strict=True, reason=reason)]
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
    # Rays from inside reach the surface at the target (t = 1) or before it (non-convex torus);
    # 1e4 away, targets and origins are rounded to float32 (ulp 1e-3 there).
    assert np.all(hits.t[:n_in] <= 1 + (1e-4 if offset == "origin" else 5e-3))


@pytest.mark.parametrize("offset", list(OFFSETS))
def test_embreex_leaks_are_reported(offset):
    """Not asserted: embreex's count is a figure for the report (printed with -s)."""
    for mesh, (V, T, inside) in MESHES.items():
        for on_planes in (False, True):
            Vs, O, D, _ = nk_leaks.leak_rays(V, T, inside, OFFSETS[offset], on_planes=on_planes)
            _, prim, _, _ = nk_oracle.embree_intersect(nk_oracle.embree_scene(Vs, T), O, D)
            print(f"embreex {mesh} {offset} on_planes={on_planes}: {int((prim < 0).sum())} leaks of {len(O)}")
            assert len(prim) == len(O)
