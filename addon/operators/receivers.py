# SPDX-License-Identifier: GPL-3.0-or-later
"""The meshes a bake writes to, checked and read on the main thread."""
import numpy as np

from .. import attributes
from ..export import receiver_arrays
from .common import UserError


class Receivers:
    """Selected meshes, their world positions and normals stacked, and (after link) where each
    one's vertices sit in the exported scene (for the "skip own faces" offset)."""

    def __init__(self, context, depsgraph, attribute, geometry=None):
        objects = [ob for ob in context.selected_objects if ob.type == "MESH"]
        if not objects:
            raise UserError("Select one or more mesh objects to bake")
        for ob in objects:
            why = attributes.refusal(ob, attribute)
            if why:
                raise UserError(f"Refused: {why}")
        owners = {}
        for ob in objects:
            owners.setdefault(ob.data.as_pointer(), []).append(ob.name)
        shared = [names for names in owners.values() if len(names) > 1]
        if shared:
            raise UserError("Refused: " + "; ".join(", ".join(n) for n in shared) + " share one mesh, which holds "
                            "one attribute; select one of them, or make them single-user")
        self.names = [ob.name for ob in objects]
        points, normals, self.slices = [], [], []
        start = 0
        for ob in objects:
            try:
                p, n = receiver_arrays(ob, depsgraph)
            except ValueError as ex:
                raise UserError(str(ex)) from None
            points.append(p)
            normals.append(n)
            self.slices.append(slice(start, start + len(p)))
            start += len(p)
        self.points = np.concatenate(points) if points else np.zeros((0, 3))
        self.normals = np.concatenate(normals) if normals else np.zeros((0, 3))
        self.ids = np.full(len(self.points), -1, np.int64)
        if geometry is not None:
            self.link(geometry)

    def link(self, geometry):
        """Each point's vertex in the exported scene, or -1 where its mesh was not exported."""
        for name, sl in zip(self.names, self.slices):
            base = geometry.vertex_base.get(name)
            self.ids[sl] = np.arange(sl.stop - sl.start) + base if base is not None else -1

    def __len__(self):
        return len(self.points)

    def write(self, context, attribute, values, domain):
        """Write every object's slice of `values`; each mesh's old attribute is replaced here.
        Everything is checked again first (a modal bake lets the user edit the scene meanwhile),
        so either every mesh is written or none."""
        import bpy
        objects = []
        for name, sl in zip(self.names, self.slices):
            ob = bpy.data.objects.get(name)
            if ob is None or ob.type != "MESH":
                raise UserError(f"{name} was removed while baking; nothing was changed")
            why = attributes.refusal(ob, attribute)
            if why or len(ob.data.vertices) != sl.stop - sl.start:
                raise UserError(f"{name} changed while baking ({why or 'vertex count'}); nothing was changed")
            objects.append((ob, sl))
        for ob, sl in objects:
            attributes.write_visibility(ob.data, attribute, values[sl], domain)
