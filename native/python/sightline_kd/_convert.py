# SPDX-License-Identifier: GPL-3.0-or-later
"""Input checks and one-time conversion of numpy inputs to what the C ABI takes."""
import ctypes

import numpy as np


def as_points(name, array, dtype=np.float32):
    """(n,3) array of any real dtype and any strides -> C-contiguous float32, converted once."""
    a = np.asarray(array)
    if a.dtype == object or not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)
                                 or a.dtype == np.bool_):
        raise TypeError(f"{name} must be a real numeric array, got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {a.shape}")
    return np.ascontiguousarray(a, dtype=dtype)


def as_triangles(array, vertex_count):
    a = np.asarray(array)
    if not np.issubdtype(a.dtype, np.integer):
        raise TypeError(f"triangles must be an integer array, got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"triangles must have shape (m, 3), got {a.shape}")
    if a.size:
        low, high = int(a.min()), int(a.max())
        if low < 0:
            raise ValueError(f"triangles has a negative vertex index ({low})")
        if high >= vertex_count:
            raise ValueError(f"triangles has vertex index {high} but there are only {vertex_count} vertices")
    return np.ascontiguousarray(a, dtype=np.int32)


def as_ray_bound(name, value, ray_count):
    """Scalar -> (1-element array, stride 0); per-ray array -> (float32 array, stride 1)."""
    a = np.asarray(value)
    if a.dtype == object or not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise TypeError(f"{name} must be a number or a numeric array, got dtype {a.dtype}")
    if a.ndim == 0:
        return np.array([a], dtype=np.float32), 0
    if a.shape != (ray_count,):
        raise ValueError(f"{name} must be a scalar or have shape ({ray_count},), got {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float32), 1


def as_threads(threads):
    if threads is None:
        return 0
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)):
        raise TypeError(f"threads must be None or a positive int, got {threads!r}")
    if threads < 1:
        raise ValueError(f"threads must be None or at least 1, got {threads}")
    return int(threads)


def pointer(array, ctype):
    return array.ctypes.data_as(ctypes.POINTER(ctype))
