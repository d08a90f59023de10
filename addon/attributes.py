# SPDX-License-Identifier: GPL-3.0-or-later
"""Checks before a bake and color-attribute writing after it, on the original mesh data."""
import numpy as np

DOMAINS = ("POINT", "CORNER")


def refusal(obj, name):
    """Why a bake into obj.data attribute `name` cannot run, or None."""
    if obj.type != "MESH":
        return f"{obj.name} is not a mesh"
    if obj.mode == "EDIT" or obj.data.is_editmode:
        return f"{obj.name} is in Edit Mode; leave Edit Mode to bake"
    if obj.data.library is not None or obj.library is not None:
        return f"{obj.name} uses linked library data, which cannot be changed; make it local first"
    if getattr(obj.data, "override_library", None) is not None:
        return f"{obj.name} uses library-override mesh data; make it local first"
    if len(obj.data.vertices) == 0:
        return f"{obj.name} has no vertices (an empty mesh): there is nothing to bake"
    if not name or not name.strip():
        return "the attribute name is empty"
    existing = obj.data.attributes.get(name)
    if existing is not None and name not in obj.data.color_attributes:
        return f"{obj.name} already has a non-color attribute called {name!r}"
    if name.startswith(".") or name in ("position", "sharp_face", "material_index"):
        return f"{name!r} is a reserved attribute name"
    return None


def per_domain(mesh, vertex_values, domain):
    """Vertex values -> values on `domain` (a corner takes its vertex's value, as Cycles'
    vertex-color bake samples each corner at its vertex)."""
    if domain == "POINT":
        return vertex_values
    if domain != "CORNER":
        raise ValueError(f"domain must be one of {DOMAINS}, got {domain!r}")
    corner_vert = np.empty(len(mesh.loops), np.int32)
    mesh.loops.foreach_get("vertex_index", corner_vert)
    return vertex_values[corner_vert]


def write_visibility(mesh, name, vertex_values, domain="POINT"):
    """Replace (or create) FLOAT_COLOR attribute `name` with RGB = value, A = 1, and make it the
    active and render color. Call only once the bake has succeeded."""
    values = np.asarray(per_domain(mesh, np.asarray(vertex_values, np.float32), domain), np.float32)
    rgba = np.empty((len(values), 4), np.float32)
    rgba[:, :3] = values[:, None]
    rgba[:, 3] = 1.0
    old = mesh.color_attributes.get(name)
    if old is not None:
        mesh.color_attributes.remove(old)
    attr = mesh.color_attributes.new(name, "FLOAT_COLOR", domain)
    attr.data.foreach_set("color", rgba.ravel())
    attr = mesh.color_attributes[name]  # re-fetch: adding an attribute may move the storage
    mesh.color_attributes.active_color = attr
    index = [a.name for a in mesh.color_attributes].index(name)
    mesh.color_attributes.render_color_index = index
    mesh.color_attributes.active_color_index = index
    mesh.update()
    return attr
