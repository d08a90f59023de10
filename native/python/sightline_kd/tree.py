# SPDX-License-Identifier: GPL-3.0-or-later
"""KDTree: the Python face of the native SAH kd-tree."""
import ctypes

import numpy as np

from . import _abi
from ._convert import as_points, as_ray_bound, as_threads, as_triangles, pointer


class Cancelled(RuntimeError):
    """A batch was cancelled through its Progress object."""


def _raise_for(status):
    if status == _abi.SL_OK:
        return
    message = (_abi.lib().sl_last_error() or b"").decode("utf-8", "replace")
    if status == _abi.SL_ERROR_INVALID_ARGUMENT:
        raise ValueError(message)
    if status == _abi.SL_ERROR_OUT_OF_MEMORY:
        raise MemoryError(message or "sightline_kd: out of memory")
    if status == _abi.SL_ERROR_CANCELLED:
        raise Cancelled(message or "cancelled")
    raise RuntimeError(f"sightline_kd internal error {status}: {message}")


class Progress:
    """Progress of one build or batch, readable and cancellable from another thread.

    Pass it as `progress=` to intersect/occluded; poll `.done` (rays finished) from any
    thread and call `.cancel()` to stop the batch early (it then raises Cancelled).
    """

    def __init__(self):
        self._c = _abi.ProgressC()
        self.total = 0

    @property
    def done(self):
        return int(self._c.done)

    @property
    def fraction(self):
        return 1.0 if self.total <= 0 else min(1.0, self.done / self.total)

    def cancel(self):
        self._c.cancel = 1

    @property
    def cancelled(self):
        return bool(self._c.cancel)

    def _reset(self, total):
        self._c.done = 0
        self.total = int(total)
        return ctypes.byref(self._c)


class Hits:
    """Closest hits of a batch: t (float32, inf on a miss), prim (int32, -1 on a miss),
    u and v (float32 barycentric weights of triangle vertices 1 and 2, as in Embree)."""

    __slots__ = ("t", "prim", "u", "v")

    def __init__(self, t, prim, u, v):
        self.t, self.prim, self.u, self.v = t, prim, u, v

    @property
    def hit(self):
        return self.prim >= 0

    def __len__(self):
        return len(self.t)

    def __repr__(self):
        return f"Hits(rays={len(self.t)}, hits={int(np.count_nonzero(self.prim >= 0))})"


BUILD_OPTION_TYPES = {
    "traversal_cost": float,
    "intersection_cost": float,
    "leaf_cost": float,
    "empty_bonus": float,
    "max_leaf_size": int,
    "max_depth": int,
    "perfect_splits": bool,
    "threads": int,
    "expected_rays": float,
    "precise_t": bool,
    "duplicate_cost": float,
    "exact_edges": bool,
}


def _options_of(c):
    """BuildOptionsC as KDTree's keyword arguments: ray_box None for the empty box (any ray)."""
    options = {name: kind(getattr(c, name)) for name, kind in BUILD_OPTION_TYPES.items()}
    lo, hi = tuple(c.ray_box_min), tuple(c.ray_box_max)
    options["ray_box"] = (lo, hi) if all(a <= b for a, b in zip(lo, hi)) else None
    return options


def default_build_options():
    c = _abi.BuildOptionsC()
    _abi.lib().sl_build_options_default(ctypes.byref(c))
    return _options_of(c)


def _ray_box(value, c):
    """ray_box: None (any ray) or (lo, hi), two 3-vectors holding every ray segment."""
    if value is None:
        return
    try:
        lo, hi = (np.asarray(v, np.float64) for v in value)
    except (TypeError, ValueError):
        raise TypeError(f"build option ray_box must be None or (lo, hi) with two 3-vectors, got {value!r}") from None
    if lo.shape != (3,) or hi.shape != (3,):
        raise TypeError(f"build option ray_box must be None or (lo, hi) with two 3-vectors, got {value!r}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
        raise ValueError(f"build option ray_box must have finite lo <= hi on every axis, got {value!r}")
    big = float(np.finfo(np.float32).max)
    if np.any(np.abs(lo) > big) or np.any(np.abs(hi) > big):
        raise ValueError(f"build option ray_box must lie within float32's range (|x| <= {big:.4g}), got {value!r}")
    # Rounded outward to float32, so the box still holds every segment.
    lo32 = np.nextafter(lo.astype(np.float32), np.float32(-np.inf))
    hi32 = np.nextafter(hi.astype(np.float32), np.float32(np.inf))
    c.ray_box_min[:] = [float(x) for x in lo32]
    c.ray_box_max[:] = [float(x) for x in hi32]


def _build_options(options):
    c = _abi.BuildOptionsC()
    _abi.lib().sl_build_options_default(ctypes.byref(c))
    for name, value in options.items():
        if name == "ray_box":
            _ray_box(value, c)
            continue
        kind = BUILD_OPTION_TYPES.get(name)
        if kind is None:
            raise TypeError(f"unknown build option {name!r}; known: {', '.join(BUILD_OPTION_TYPES)}, ray_box")
        if name == "threads" and value is None:
            value = 0
        if kind is bool:
            if not isinstance(value, (bool, int, np.integer)):
                raise TypeError(f"build option {name} must be a bool, got {value!r}")
            value = int(bool(value))
        elif kind is int:
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise TypeError(f"build option {name} must be an int, got {value!r}")
        elif isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise TypeError(f"build option {name} must be a number, got {value!r}")
        setattr(c, name, kind(value) if kind is not bool else value)
    return c


def _algorithm(name):
    key = str(name).lower() if isinstance(name, str) else None
    if key not in _abi.ALGORITHMS:
        raise ValueError(f"algorithm must be one of {sorted(_abi.ALGORITHMS)}, got {name!r}")
    return _abi.ALGORITHMS[key]


class KDTree:
    """SAH kd-tree over triangles, traversed with Havran's TA_B (or the TA_A baseline).

    KDTree(vertices (n,3), triangles (m,3), **build_options). Build options:
    traversal_cost, intersection_cost, leaf_cost, empty_bonus, max_leaf_size, max_depth,
    perfect_splits, threads (None or 0 = all cores), expected_rays (0 = any number; given,
    the tree stops subdividing where a split would cost more to build than it saves those
    rays), ray_box (None, or (lo, hi) holding every ray segment to be traced: triangles that
    cannot meet it are left out; stats["culled_triangles"] counts them), precise_t (True: a
    hit's t from the triangle's plane in double, the default; False: t from the plane in float,
    as Embree's, faster and off by float rounding; hit or miss is the edge test's in both;
    the build is the same), duplicate_cost (the SAH's price of each triangle a split lists in
    both children, >= 0; 0 is the plain SAH), exact_edges (False, the default: hit or miss is
    the float watertight test's, which a ray passing within a fraction of an ulp of an edge may
    fall on the wrong side of; True: as exact arithmetic says for the given float32 ray and
    corners, at 1.05x to 1.4x the trace time; the build is the same). `options` holds what the
    tree was built with. The tree is immutable and safe to query from many threads at once.
    """

    def __init__(self, vertices, triangles, progress=None, **build_options):
        lib = _abi.lib()
        v = as_points("vertices", vertices)
        t = as_triangles(triangles, len(v))
        options = _build_options(build_options)
        handle = ctypes.c_void_p()
        progress_ref = progress._reset(len(t)) if progress is not None else None
        status = lib.sl_tree_build(pointer(v, ctypes.c_float), len(v), pointer(t, ctypes.c_int32), len(t),
                                   ctypes.byref(options), progress_ref, ctypes.byref(handle))
        _raise_for(status)
        self._handle = handle
        self._lib = lib
        self.triangle_count = len(t)
        self._options = _options_of(options)

    @property
    def options(self):
        """The build options this tree was built with, defaults filled in (a new dict)."""
        return dict(self._options)

    def close(self):
        handle, self._handle = getattr(self, "_handle", None), None
        if handle:
            self._lib.sl_tree_release(handle)

    def __del__(self):
        self.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _live_handle(self):
        if not self._handle:
            raise ValueError("this KDTree has been closed")
        return self._handle

    @property
    def stats(self):
        s = _abi.TreeStatsC()
        _raise_for(self._lib.sl_tree_stats(self._live_handle(), ctypes.byref(s)))
        report = {name: getattr(s, name) for name, _ in _abi.TreeStatsC._fields_
                  if name not in ("bounds_min", "bounds_max")}
        report["bounds_min"] = tuple(s.bounds_min)
        report["bounds_max"] = tuple(s.bounds_max)
        return report

    def _rays(self, origins, directions, tmin, tmax, algorithm, threads):
        o = as_points("origins", origins)
        d = as_points("directions", directions)
        if len(o) != len(d):
            raise ValueError(f"origins has {len(o)} rays but directions has {len(d)}")
        lo, lo_stride = as_ray_bound("tmin", tmin, len(o))
        hi, hi_stride = as_ray_bound("tmax", tmax, len(o))
        return o, d, lo, lo_stride, hi, hi_stride, _algorithm(algorithm), as_threads(threads)

    def intersect(self, origins, directions, tmin=0.0, tmax=np.inf, algorithm="ta_b", threads=None,
                  progress=None):
        """Closest hit of each ray; returns Hits."""
        handle = self._live_handle()
        o, d, lo, los, hi, his, alg, nthreads = self._rays(origins, directions, tmin, tmax, algorithm, threads)
        n = len(o)
        t = np.empty(n, np.float32)
        prim = np.empty(n, np.int32)
        u = np.empty(n, np.float32)
        v = np.empty(n, np.float32)
        progress_ref = progress._reset(n) if progress is not None else None
        f = ctypes.c_float
        _raise_for(self._lib.sl_intersect(handle, n, pointer(o, f), pointer(d, f), pointer(lo, f), los,
                                          pointer(hi, f), his, alg, nthreads, pointer(t, f),
                                          pointer(prim, ctypes.c_int32), pointer(u, f), pointer(v, f),
                                          progress_ref))
        return Hits(t, prim, u, v)

    def trace_order(self, origins, directions, threads=None):
        """The order intersect and occluded trace these rays in: the batch positions, int64, one
        per ray (0, 1, 2, ... where the batch keeps its order). A batch whose neighbours could
        not share a packet is sorted when that makes them coherent (shadow rays from scattered
        surface points); the answers do not depend on it. Made on `threads` threads as the
        queries make it, and the same for any number. For measurement and tests."""
        handle = self._live_handle()
        o, d, *_, nthreads = self._rays(origins, directions, 0.0, np.inf, "ta_b", threads)
        out = np.empty(len(o), np.int64)
        f = ctypes.c_float
        _raise_for(self._lib.sl_ray_order(handle, len(o), pointer(o, f), pointer(d, f), nthreads,
                                          pointer(out, ctypes.c_int64)))
        return out

    def occluded(self, origins, directions, tmin=0.0, tmax=np.inf, algorithm="ta_b", threads=None,
                 progress=None):
        """True where any triangle is hit with tmin <= t <= tmax (stops at the first hit)."""
        handle = self._live_handle()
        o, d, lo, los, hi, his, alg, nthreads = self._rays(origins, directions, tmin, tmax, algorithm, threads)
        n = len(o)
        out = np.empty(n, np.uint8)
        progress_ref = progress._reset(n) if progress is not None else None
        f = ctypes.c_float
        _raise_for(self._lib.sl_occluded(handle, n, pointer(o, f), pointer(d, f), pointer(lo, f), los,
                                         pointer(hi, f), his, alg, nthreads, pointer(out, ctypes.c_uint8),
                                         progress_ref))
        return out.view(np.bool_)
