# SPDX-License-Identifier: GPL-3.0-or-later
"""Where a shadow ray that starts on a surface really starts.

Three strategies, compared in tests/addon/test_offset.py and README ("Shadow-ray origins"):
  "normal"  - move the origin along the surface normal (flipped to the ray's side) by 256
              float32 ULPs of each coordinate, or, for coordinates near 0 where ULPs vanish, by
              an absolute step (Wachter and Binder, Ray Tracing Gems ch. 6). Their constants
              (1/32 and 1/65536) assume a scene of size ~1; here both are relative to the
              scene's magnitude, so the method works at any scale. The default.
  "epsilon" - keep the origin and start the ray at a fixed world distance EPSILON.
  "skip"    - start at t = 0 and ignore hits on the triangles that share the origin vertex
              (re-casting past them).
"""
import numpy as np

METHODS = ("normal", "epsilon", "skip")
EPSILON = 1e-4          # world units, for the "epsilon" method
_INT_SCALE = 256.0      # ULPs per unit normal
_FLOAT_SCALE = 1.0 / 65536.0
_ORIGIN = 1.0 / 32.0    # below this magnitude ULPs are too fine: use an absolute step
# A camera bake counts the rays that meet the scene's box (SurfaceRays.count_meeting) on an
# even sample of this many rays per batch (SurfaceRays.sample): the count only sizes a tree, and
# on a 491k-vertex light bake of two lights at 16 samples (15.7M rays) testing every ray took
# 1.3 s, more than the trace. A light bake counts on rays of its own (visibility.COUNT_RAYS),
# made from a sample of its receivers, since it has not made its rays when its tree is built.
COUNT_SAMPLE = 1 << 16


def scene_magnitude(tree, points):
    """Largest absolute coordinate of the scene (tree bounds), or of the points without a tree."""
    try:
        st = tree.stats
        bounds = [max(max(abs(x) for x in st["bounds_min"]), max(abs(x) for x in st["bounds_max"]))]
    except (AttributeError, KeyError, ValueError, TypeError):
        bounds = points
    return magnitude_of(bounds)


def offset_along_normal(points, normals, directions, magnitude=1.0):
    """float32 origins moved off the surface towards the side the rays leave from."""
    p = np.ascontiguousarray(points, np.float32)
    n = np.asarray(normals, np.float32)
    side = np.sign(np.einsum("ij,ij->i", n.astype(np.float64), np.asarray(directions, np.float64)))
    side[side == 0] = 1.0
    # Per coordinate, as whole (N, 3) arrays: numpy broadcasts over an axis of 3 several times
    # slower than it works on arrays of one shape.
    return _moved(p, n * np.repeat(side.astype(np.float32), 3).reshape(-1, 3), magnitude)


def _moved(p, n, magnitude):
    """float32 points p moved along the float32 normals n, turned to their side already."""
    of_i = (_INT_SCALE * n).astype(np.int32)
    bits = p.view(np.int32)
    moved = (bits + np.where(p < 0, -of_i, of_i)).view(np.float32)
    near_zero = np.abs(p) < np.float32(_ORIGIN * magnitude)
    return np.where(near_zero, p + np.float32(_FLOAT_SCALE * magnitude) * n, moved)


def origin_boxes(points, normals, goal_boxes, method, magnitude, only=None):
    """For each (lo, hi) in goal_boxes, a float64 (lo, hi) holding the origin of every ray
    prepare_from_surface can make from these points (float64, normals as it gets them)
    towards a goal inside it, or None where no point counts; only: per goal box, a bool mask
    of the points that count, or None for all. The whole answer is None where there is no
    point or one is not finite (the rays are then not bounded here). "normal" moves each
    point to one side of its surface, the one the ray leaves towards: both sides count where
    the goals lie across the point's tangent plane (or within rounding of it), one where they
    lie wholly on one side."""
    p = np.asarray(points, np.float64)
    if len(p) == 0 or not np.isfinite(p).all():
        return None
    only = only or [None] * len(goal_boxes)

    def column_box(cols):
        if len(cols[0]) == 0:
            return None
        return np.array([c.min() for c in cols], np.float64), np.array([c.max() for c in cols], np.float64)

    if method != "normal":
        o = p.astype(np.float32).T
        return [column_box(o if mask is None else o[:, mask]) for mask in only]
    n32 = np.ascontiguousarray(normals, np.float32)
    if not np.isfinite(n32).all():
        return None
    n = n32.astype(np.float64)
    abs_n = np.abs(n)
    norm1 = float((abs_n @ np.ones(3)).max())
    reach_p = float(np.abs(p).max())
    n_dot_p = np.einsum("ij,ij->i", n, p)
    sides = []
    for lo, hi in goal_boxes:
        centre, half = (np.asarray(lo, np.float64) + hi) / 2.0, (np.asarray(hi, np.float64) - lo) / 2.0
        # n . (x - p) over the box's points x is linear in x: its extremes lie at
        # n . centre - n . p -+ sum |n_k| half_k. The side offset_along_normal takes is the sign
        # of n . (goal - p) as rounded in float64, and these sums round too, each by a few ulps
        # of |n| (|goal| + |p|) at most: the margin, far above that for every point, decides
        # nothing on its own.
        middle = n @ centre - n_dot_p
        spread = abs_n @ half
        margin = 1e-9 * norm1 * (float(np.abs(centre).max() + half.max()) + reach_p)
        # Some goal with n . d >= 0 (a sign of 0 is the front's), some with n . d < 0.
        sides.append((middle + spread >= -margin, middle - spread <= margin))
    if any(mask is not None for mask in only):
        sides = [(f, b) if mask is None else (f & mask, b & mask) for (f, b), mask in zip(sides, only)]
    # The origins on each side, as the rays' own offset_along_normal moves them: every point's
    # front, and the back only of points that some light lies behind (a receiver lit from both
    # sides, a light across its plane).
    p32 = np.ascontiguousarray(p, np.float32)
    front_o = _moved(p32, n32, magnitude).T
    any_back = np.logical_or.reduce([back for _, back in sides])
    back_o = _moved(p32[any_back], -n32[any_back], magnitude).T
    boxes = []
    for front, back in sides:
        if front.all() and not back.any():
            boxes.append(column_box(front_o))
        else:
            boxes.append(column_box([np.concatenate([front_o[k][front], back_o[k][back[any_back]]])
                                     for k in range(3)]))
    return boxes


def padded_box(lo, hi):
    """(lo, hi) widened by more than a float32 segment's rounding: a point o + t d computed
    from float32 values inside the box lies at most about 3 ulps of the axis's largest
    magnitude outside it, against 2^-20 of it here."""
    pad = np.maximum(np.abs(lo), np.abs(hi)) * 2.0 ** -20
    return lo - pad, hi + pad


class SurfaceRays:
    """Rays that start on a surface, offset by `method` and ready for the native query: float32
    origins o, directions d, bounds tmin and tmax ("skip" keeps the surface points)."""

    def __init__(self, method, o, d, tmin, tmax):
        self.method, self.o, self.d, self.tmin, self.tmax = method, o, d, tmin, tmax
        self.stands_for = len(o)  # the rays count_meeting counts for (sample())

    def __len__(self):
        return len(self.o)

    def box(self):
        """(lo, hi) holding every segment o + t d, t in [tmin, tmax], or None if a ray is
        unbounded. From the float32 values the query gets, in float64."""
        if len(self.o) == 0:
            return None
        t1 = np.broadcast_to(np.asarray(self.tmax, np.float32), (len(self.o),))
        if not np.all(np.isfinite(t1)):
            return None
        # 0 <= tmin <= tmax: the segment lies between o and its far end, computed in float32
        # (one pass over the rays) and then widened by more than that arithmetic's rounding:
        # at most 3 ulps of the axis's largest magnitude, against 2^-20 of it here.
        # One tmax for all (a bake's segments end at t = 1): a scalar, which numpy multiplies
        # several times faster than a column broadcast over an axis of 3.
        t = t1[0] if t1.min() == t1.max() else np.repeat(t1, 3).reshape(-1, 3)
        far = self.o + t * self.d
        # Per column: numpy reduces a strided column about 9x faster than it reduces axis 0.
        lo = np.array([min(self.o[:, k].min(), far[:, k].min()) for k in range(3)], np.float64)
        hi = np.array([max(self.o[:, k].max(), far[:, k].max()) for k in range(3)], np.float64)
        return padded_box(lo, hi)

    def sample(self, size=COUNT_SAMPLE):
        """An even sample of at most about `size` of these rays, which stands for all of them
        in count_meeting (itself where there are no more)."""
        total = len(self.o)
        if total <= size:
            return self
        step = -(-total // size)
        pick = lambda a: np.ascontiguousarray(a[::step]) if np.ndim(a) else a  # noqa: E731
        out = SurfaceRays(self.method, pick(self.o), pick(self.d), pick(self.tmin), pick(self.tmax))
        out.stands_for = self.stands_for
        return out

    def count_meeting(self, lo, hi):
        """How many segments meet the box (lo, hi) (slab test in float32: an estimate, for
        sizing a tree by the rays that will enter it). A sample's count is scaled to the rays
        it stands for."""
        n = len(self.o)
        if n == 0:
            return 0
        near = np.broadcast_to(np.asarray(self.tmin, np.float32), (n,)).copy()
        far = np.broadcast_to(np.asarray(self.tmax, np.float32), (n,)).copy()
        with np.errstate(divide="ignore", invalid="ignore"):
            for k in range(3):
                o, d = self.o[:, k], self.d[:, k]
                a = (np.float32(lo[k]) - o) / d
                b = (np.float32(hi[k]) - o) / d
                # Parallel to the slab: inside it for every t (-inf, inf), or for none (inf, inf).
                inside = (o >= lo[k]) & (o <= hi[k])
                parallel = d == 0
                a = np.where(parallel, np.where(inside, -np.inf, np.inf), a)
                b = np.where(parallel, np.inf, b)
                np.maximum(near, np.minimum(a, b), out=near)
                np.minimum(far, np.maximum(a, b), out=far)
        met = int(np.count_nonzero(near <= far))
        return met if self.stands_for == n else int(round(met * self.stands_for / n))


def prepare_from_surface(points, normals, targets_or_dirs, is_segment, tmax, method, magnitude):
    """The rays occluded_from_surface traces (see there), without tracing them."""
    if method not in METHODS:
        raise ValueError(f"offset method must be one of {METHODS}, got {method!r}")
    p = np.asarray(points, np.float64)
    goal = np.asarray(targets_or_dirs, np.float64)
    tmax = np.broadcast_to(np.asarray(tmax, np.float64), (len(p),)).astype(np.float32)
    if method == "normal":
        d_guess = goal - p if is_segment else goal
        o = offset_along_normal(p, normals, d_guess, magnitude)
        d = goal - o if is_segment else goal
        return SurfaceRays(method, o, d.astype(np.float32), np.float32(0.0), tmax)
    d = goal - p if is_segment else goal
    if method == "epsilon":
        length = np.linalg.norm(d, axis=1)
        with np.errstate(divide="ignore"):
            tmin = np.where(length > 0, EPSILON / np.maximum(length, 1e-300), np.inf)
        return SurfaceRays(method, p.astype(np.float32), d.astype(np.float32), tmin.astype(np.float32), tmax)
    return SurfaceRays(method, p.astype(np.float32), d.astype(np.float32), np.float32(0.0), tmax)


def occluded_prepared(tree, rays, receiver_ids=None, triangles=None, run=None, **query):
    """Occlusion of prepared SurfaceRays."""
    run = run or (lambda fn, n, *a, **k: fn(*a, **k))
    if rays.method == "skip":
        return _occluded_skipping_own(tree, rays.o, rays.d, rays.tmax, receiver_ids, triangles, run, **query)
    return run(tree.occluded, len(rays), rays.o, rays.d, tmin=rays.tmin, tmax=rays.tmax, **query)


def occluded_from_surface(tree, points, normals, targets_or_dirs, is_segment, tmax, method,
                          receiver_ids=None, triangles=None, run=None, magnitude=None, **query):
    """Occlusion of rays that start on a surface.

    points, normals: (N,3) per ray. targets_or_dirs: segment end points when is_segment (then
    the ray covers t in [0, tmax] of target - origin, tmax <= 1), else directions.
    receiver_ids: (N,) global vertex index of each origin (for "skip"; -1 = not in the scene).
    run(fn, n, *args, **kw): calls a native query, so a caller can track progress.
    magnitude: the scene's magnitude for the "normal" offset (default: from the tree's bounds).
    """
    if magnitude is None:
        magnitude = scene_magnitude(tree, np.asarray(points, np.float64))
    rays = prepare_from_surface(points, normals, targets_or_dirs, is_segment, tmax, method, magnitude)
    return occluded_prepared(tree, rays, receiver_ids, triangles, run, **query)


def magnitude_of(vertices):
    """The largest absolute coordinate of a scene's vertices (1 when there is none, or it is
    not finite): the scale of the "normal" offset, also when it must be known before the tree."""
    v = np.asarray(vertices, np.float64)
    m = float(np.max(np.abs(v))) if v.size else 0.0
    return m if np.isfinite(m) and m > 0 else 1.0


def _occluded_skipping_own(tree, p, d, tmax, receiver_ids, triangles, run, rounds=16, **query):
    n = len(p)
    blocked = np.zeros(n, bool)
    if receiver_ids is None or triangles is None:
        receiver_ids = np.full(n, -1, np.int64)
        triangles = np.zeros((0, 3), np.int32)
    lo = np.zeros(n, np.float32)
    hi = tmax.astype(np.float32)
    o = p.astype(np.float32)
    dd = d.astype(np.float32)
    active = np.arange(n)
    for _ in range(rounds):
        if active.size == 0:
            break
        hits = run(tree.intersect, active.size, o[active], dd[active], tmin=lo[active], tmax=hi[active], **query)
        hit = hits.prim >= 0
        own = np.zeros(active.size, bool)
        if len(triangles):
            tri = triangles[np.where(hit, hits.prim, 0)]
            own = hit & (tri == receiver_ids[active, None]).any(axis=1)
        blocked[active[hit & ~own]] = True
        again = active[own]
        lo[again] = np.nextafter(hits.t[own], np.float32(np.inf))
        active = again
    # A ray still stuck on its own triangles after many rounds lies inside them: count it free.
    return blocked
