# SPDX-License-Identifier: GPL-3.0-or-later
"""Shadow rays that start exactly on the floor, walls and roofs of an axis-aligned box city
(planes the SAH build splits at), with an exact answer from nk_oracle.segment_meets_boxes."""
import numpy as np

import nk_oracle
import nk_scenes

F32 = np.float32


def city(blocks=8, seed=7):
    boxes = nk_scenes.box_city_boxes(blocks, seed)
    V, T = nk_scenes.boxes_mesh(boxes)
    return boxes, V, T


def _lights(rng, n, blocks, z=12.0):
    return np.column_stack([rng.uniform(-1, blocks + 1, n), rng.uniform(-1, blocks + 1, n),
                            np.full(n, z)]).astype(F32)


def floor_points(rng, n, blocks):
    return np.column_stack([rng.uniform(-0.9, blocks + 0.9, n), rng.uniform(-0.9, blocks + 0.9, n),
                            np.zeros(n)]).astype(F32)


def wall_points(rng, boxes, n):
    """Points exactly on building walls (x or y faces) and roofs; returns (P, axis, sign) where
    axis/sign give the face's outward normal (axis 2 = roof)."""
    b = boxes[1:][rng.integers(0, len(boxes) - 1, n)]
    lo, hi = b[:, 0].astype(np.float64), b[:, 1].astype(np.float64)
    P = lo + rng.random((n, 3)) * (hi - lo)
    axis = rng.integers(0, 3, n)
    sign = rng.integers(0, 2, n)
    rows = np.arange(n)
    P = P.astype(F32)
    P[rows, axis] = np.where(sign == 1, b[rows, 1, axis], b[rows, 0, axis])
    return P, axis, sign * 2 - 1


def shadow_rays(kind, n=4000, blocks=8, seed=0, boxes=None):
    """(O, D) of one family; D = light - O so the segment t in [tmin, 1] ends at the light."""
    rng = np.random.default_rng(seed)
    if kind == "floor":
        O = floor_points(rng, n, blocks)
    elif kind == "walls":
        O, _, _ = wall_points(rng, boxes, n)
    else:
        raise ValueError(kind)
    L = _lights(rng, n, blocks)
    return O, (L - O).astype(F32)


def with_zero_components(D, rng, negative):
    """Zero one or two of x, y (sign chosen) so the ray runs parallel to split planes."""
    D = D.copy()
    zero = F32(-0.0) if negative else F32(0.0)
    pick = rng.integers(0, 3, len(D))
    D[pick == 0, 0] = zero
    D[pick == 1, 1] = zero
    D[pick == 2, 0:2] = zero
    return D


def floor_in_plane(rng, n, boxes, blocks):
    """Rays lying in the floor plane z = 0 between two floor points outside every building.
    The floor's own (coplanar) triangles are not hit; buildings are hit at their wall bases."""
    def outside(P):
        ok = np.ones(len(P), bool)
        for lo, hi in boxes[1:]:
            ok &= ~((P[:, 0] >= lo[0]) & (P[:, 0] <= hi[0]) & (P[:, 1] >= lo[1]) & (P[:, 1] <= hi[1]))
        return ok
    A = floor_points(rng, 4 * n, blocks)
    B = floor_points(rng, 4 * n, blocks)
    keep = outside(A) & outside(B)
    A, B = A[keep][:n], B[keep][:n]
    D = (B - A).astype(F32)
    D[:, 2] = np.where(rng.random(len(D)) < 0.5, F32(0.0), F32(-0.0))
    return A, D


def wall_in_plane(rng, n, boxes):
    """Rays from a wall point heading up inside the wall's plane (direction component along the
    wall normal +-0)."""
    O, axis, _ = wall_points(rng, boxes, 3 * n)
    keep = axis < 2
    O, axis = O[keep][:n], axis[keep][:n]
    D = np.column_stack([rng.uniform(-1, 1, len(O)), rng.uniform(-1, 1, len(O)), rng.uniform(0.5, 2, len(O))])
    D = D.astype(F32)
    rows = np.arange(len(O))
    D[rows, axis] = np.where(rng.random(len(O)) < 0.5, F32(0.0), F32(-0.0))
    return O, D


FAMILIES = ("floor", "walls", "floor_zero+", "floor_zero-", "walls_zero+", "walls_zero-", "floor_in_plane",
            "wall_in_plane")


def family(kind, boxes, n=4000, blocks=8, seed=0):
    """(O, D, tmax) of one named family of rays starting exactly on split planes."""
    rng = np.random.default_rng(1000 + seed)
    base = kind.split("_zero")[0]
    if kind in ("floor", "walls") or "_zero" in kind:
        O, D = shadow_rays(base, n, blocks, seed=seed, boxes=boxes)
        if "_zero" in kind:
            D = with_zero_components(D, rng, negative=kind.endswith("-"))
        return O, D, 1.0
    if kind == "floor_in_plane":
        O, D = floor_in_plane(rng, n, boxes, blocks)
        return O, D, 1.0
    if kind == "wall_in_plane":
        O, D = wall_in_plane(rng, n, boxes)
        return O, D, np.inf  # unbounded: the ray must leave the wall through an edge
    raise ValueError(kind)


def oracle_boxes(boxes, kind):
    """Boxes whose closed volume a segment must meet to be occluded. In-plane floor rays slide
    over the floor's top face, which is coplanar and so never hit: leave the floor out."""
    return boxes[1:] if kind == "floor_in_plane" else boxes


def assert_ta_b_exact(kind, build, tmin=1e-4):
    """TA_B, on the tree build(V, T, ray_count) over the city, answers the family `kind` of
    split-plane rays exactly as the boxes' closed volumes do, any hit and closest hit alike.
    Returns the tree."""
    boxes, V, T = city()
    O, D, tmax = family(kind, boxes)
    tree = build(V, T, len(O))
    truth, _ = nk_oracle.segment_meets_boxes(O, D, tmin, tmax, oracle_boxes(boxes, kind))
    assert int((tree.occluded(O, D, tmin=tmin, tmax=tmax) != truth).sum()) == 0
    assert int((tree.intersect(O, D, tmin=tmin, tmax=tmax).hit != truth).sum()) == 0
    return tree
