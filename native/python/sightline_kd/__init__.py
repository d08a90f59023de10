# SPDX-License-Identifier: GPL-3.0-or-later
"""sightline_kd: SAH kd-tree ray queries (Havran's TA_B) for numpy, through a C ABI.

    import sightline_kd as sk
    tree = sk.KDTree(vertices, triangles)
    hits = tree.intersect(origins, directions)         # Hits: t, prim, u, v
    blocked = tree.occluded(origins, directions, tmax=1.0)

Pure Python over ctypes: no bpy, no CPython extension module.
"""
from ._abi import library_path, platform_tag
from .tree import Cancelled, Hits, KDTree, Progress, default_build_options

__all__ = ["KDTree", "Hits", "Progress", "Cancelled", "default_build_options", "library_path",
           "platform_tag", "version", "packet_lanes"]


def version():
    from . import _abi
    return _abi.lib().sl_version_string().decode()


def packet_lanes():
    """Rays per packet in TA_B's packet walk on this CPU: 8 with AVX2, else 4 (the environment
    variable SIGHTLINE_PACKET_LANES=4 keeps 4). The answers do not depend on it."""
    from . import _abi
    return int(_abi.lib().sl_packet_lanes())
