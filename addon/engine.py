# SPDX-License-Identifier: GPL-3.0-or-later
"""Where the add-on gets sightline_kd from.

The extension zip ships the wrapper and its compiled library as a subpackage of the extension
(`<extension>/sightline_kd/`, see mk/extension.mk), so an installed add-on imports its own copy
and never anything from sys.path. Only a development checkout, where the add-on is imported
without that subpackage, falls back to a `sightline_kd` on sys.path (native/python).
"""
import importlib

ALGORITHMS = {"TA_B": "ta_b", "TA_A": "ta_a"}


def exact_edges_note(tree):
    """What a summary says of a tree built with exact edges (nothing for the float test)."""
    return "; exact edges" if tree.options["exact_edges"] else ""


def kd():
    package = __package__.rpartition(".")[0]  # the extension root, e.g. bl_ext.user_default.sightline
    if package:
        try:
            return importlib.import_module(package + ".sightline_kd")
        except ModuleNotFoundError as ex:
            if ex.name != package + ".sightline_kd":
                raise
    return importlib.import_module("sightline_kd")


def build_tree(geometry, progress=None, expected_rays=0, ray_box=None, exact_edges=False):
    """A KDTree over exported geometry, or None for an empty scene (nothing can block).

    expected_rays: how many rays the tree is built for (0 = any number). A bake or a cast
    knows, and a tree for 100k rays over 200k triangles stops subdividing where a split would
    cost more to build than it saves those rays: the same answers, built 2 to 6 times faster.
    ray_box: (lo, hi) holding every ray segment, or None; triangles no ray can reach (a ground
    plane under the receivers, lit from above) are left out of the tree.
    exact_edges: hit or miss as exact arithmetic says where the float edge test could be wrong
    (KDTree's exact_edges); the tree's `options` say what it was built with.
    """
    if geometry.triangle_count == 0:
        return None
    return kd().KDTree(geometry.vertices, geometry.triangles, progress=progress, expected_rays=float(expected_rays),
                       ray_box=ray_box, exact_edges=bool(exact_edges))


class EmptyTree:
    """Stands in for a tree over no triangles: nothing is ever hit."""

    def __init__(self, exact_edges=False):
        self.options = {"exact_edges": bool(exact_edges)}  # as asked, like a KDTree's

    def occluded(self, origins, directions, **kwargs):
        import numpy as np
        return np.zeros(len(origins), bool)

    def intersect(self, origins, directions, **kwargs):
        import numpy as np
        n = len(origins)
        hits = kd().Hits(np.full(n, np.inf, np.float32), np.full(n, -1, np.int32),
                         np.zeros(n, np.float32), np.zeros(n, np.float32))
        return hits
