# SPDX-License-Identifier: GPL-3.0-or-later
"""ctypes mirror of native/include/sightline_kd.h, and the loading of the shared library.

One compiled library per platform serves every Python (3.11 and 3.13, Blender 4.2 to 5.3),
because it is a plain C ABI loaded with ctypes, not a CPython extension module.
"""
import ctypes
import os
import platform
import sys

ABI_VERSION = 6

SL_OK = 0
SL_ERROR_INVALID_ARGUMENT = 1
SL_ERROR_OUT_OF_MEMORY = 2
SL_ERROR_CANCELLED = 3
SL_ERROR_INTERNAL = 4

ALGORITHMS = {"ta_b": 0, "ta_a": 1, "ta_b_single": 2}


class BuildOptionsC(ctypes.Structure):
    _fields_ = [
        ("traversal_cost", ctypes.c_float),
        ("intersection_cost", ctypes.c_float),
        ("leaf_cost", ctypes.c_float),
        ("empty_bonus", ctypes.c_float),
        ("max_leaf_size", ctypes.c_int32),
        ("max_depth", ctypes.c_int32),
        ("perfect_splits", ctypes.c_int32),
        ("threads", ctypes.c_int32),
        ("expected_rays", ctypes.c_double),
        ("ray_box_min", ctypes.c_float * 3),
        ("ray_box_max", ctypes.c_float * 3),
        ("precise_t", ctypes.c_int32),
        ("duplicate_cost", ctypes.c_float),
        ("exact_edges", ctypes.c_int32),
    ]


class TreeStatsC(ctypes.Structure):
    _fields_ = [
        ("triangles", ctypes.c_int64),
        ("degenerate_triangles", ctypes.c_int64),
        ("culled_triangles", ctypes.c_int64),
        ("nodes", ctypes.c_int64),
        ("leaves", ctypes.c_int64),
        ("empty_leaves", ctypes.c_int64),
        ("max_depth", ctypes.c_int64),
        ("triangle_refs", ctypes.c_int64),
        ("bytes", ctypes.c_int64),
        ("build_seconds", ctypes.c_double),
        ("sah_cost", ctypes.c_double),
        ("bounds_min", ctypes.c_float * 3),
        ("bounds_max", ctypes.c_float * 3),
    ]


class ProgressC(ctypes.Structure):
    _fields_ = [
        ("done", ctypes.c_int64),
        ("cancel", ctypes.c_int32),
        ("reserved", ctypes.c_int32),
    ]


def platform_tag():
    """Blender's platform name for this machine, e.g. 'linux-x64'."""
    machine = platform.machine().lower()
    arch = {"x86_64": "x64", "amd64": "x64", "arm64": "arm64", "aarch64": "arm64"}.get(machine, machine)
    system = {"win32": "windows", "darwin": "macos"}.get(sys.platform, "linux" if sys.platform.startswith("linux") else sys.platform)
    return f"{system}-{arch}"


LIBRARY_NAMES = {
    "linux-x64": "libsightline_kd.so",
    "windows-x64": "sightline_kd.dll",
    "macos-arm64": "libsightline_kd.dylib",  # reserved: not built yet
    "macos-x64": "libsightline_kd.dylib",    # reserved: not built yet
}
BUILT_PLATFORMS = ("linux-x64", "windows-x64")


def library_path():
    override = os.environ.get("SIGHTLINE_KD_LIBRARY")
    if override:
        return override
    tag = platform_tag()
    name = LIBRARY_NAMES.get(tag)
    if name is None or tag not in BUILT_PLATFORMS:
        raise OSError(f"sightline_kd is not built for platform {tag!r}; "
                      f"it is built for: {', '.join(BUILT_PLATFORMS)}")
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "lib", name)


def _declare(lib):
    f32p = ctypes.POINTER(ctypes.c_float)
    i32p = ctypes.POINTER(ctypes.c_int32)
    u8p = ctypes.POINTER(ctypes.c_uint8)
    i64 = ctypes.c_int64
    i32 = ctypes.c_int32
    tree_p = ctypes.c_void_p
    progress_p = ctypes.POINTER(ProgressC)
    signatures = {
        "sl_abi_version": (i32, []),
        "sl_version_string": (ctypes.c_char_p, []),
        "sl_last_error": (ctypes.c_char_p, []),
        "sl_build_options_default": (None, [ctypes.POINTER(BuildOptionsC)]),
        "sl_packet_lanes": (i32, []),
        "sl_tree_build": (i32, [f32p, i64, i32p, i64, ctypes.POINTER(BuildOptionsC), progress_p,
                                ctypes.POINTER(tree_p)]),
        "sl_tree_release": (None, [tree_p]),
        "sl_tree_stats": (i32, [tree_p, ctypes.POINTER(TreeStatsC)]),
        "sl_intersect": (i32, [tree_p, i64, f32p, f32p, f32p, i64, f32p, i64, i32, i32,
                               f32p, i32p, f32p, f32p, progress_p]),
        "sl_occluded": (i32, [tree_p, i64, f32p, f32p, f32p, i64, f32p, i64, i32, i32,
                              u8p, progress_p]),
        "sl_ray_order": (i32, [tree_p, i64, f32p, f32p, i32, ctypes.POINTER(i64)]),
    }
    for name, (restype, argtypes) in signatures.items():
        fn = getattr(lib, name)
        fn.restype = restype
        fn.argtypes = argtypes
    return lib


_lib = None


def lib():
    """The loaded library, loaded on first use so that importing never fails."""
    global _lib
    if _lib is None:
        path = library_path()
        if not os.path.exists(path):
            raise OSError(f"sightline_kd native library not found at {path} "
                          f"(platform {platform_tag()}); build it with `make native`")
        loaded = _declare(ctypes.CDLL(path))
        found = loaded.sl_abi_version()
        if found != ABI_VERSION:
            raise OSError(f"sightline_kd library at {path} has ABI {found}, wrapper expects {ABI_VERSION}")
        _lib = loaded
    return _lib
