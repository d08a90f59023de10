# SPDX-License-Identifier: GPL-3.0-or-later
"""A snapshot of everything a bake could touch, to prove that a refused, failed or cancelled
bake changed nothing: every mesh's geometry and attributes (values included), the objects,
the selection, the active object and the mode."""
import bpy
import numpy as np

FIELDS = {"FLOAT_COLOR": "color", "BYTE_COLOR": "color", "FLOAT_VECTOR": "vector", "FLOAT2": "vector",
          "QUATERNION": "value", "FLOAT4X4": "value", "INT32_2D": "value"}
WIDTH = {"FLOAT_COLOR": 4, "BYTE_COLOR": 4, "FLOAT_VECTOR": 3, "FLOAT2": 2, "INT32_2D": 2, "QUATERNION": 4,
         "FLOAT4X4": 16}


def attribute_values(attr):
    field = FIELDS.get(attr.data_type, "value")
    if attr.data_type == "STRING":
        return tuple(item.value for item in attr.data)
    out = np.empty(len(attr.data) * WIDTH.get(attr.data_type, 1), np.float64)
    attr.data.foreach_get(field, out)
    return out.tobytes()


def mesh_state(me):
    attrs = {a.name: (a.domain, a.data_type, attribute_values(a)) for a in me.attributes}
    return {
        "counts": (len(me.vertices), len(me.edges), len(me.polygons)),
        "attributes": attrs,
        "active_color": me.color_attributes.active_color_name,
        "render_color_index": me.color_attributes.render_color_index,
    }


def snapshot():
    state = {"meshes": {me.name_full: mesh_state(me) for me in bpy.data.meshes},
             "objects": sorted(ob.name_full for ob in bpy.data.objects),
             "selected": sorted(ob.name_full for ob in bpy.context.selected_objects),
             "active": bpy.context.view_layer.objects.active.name_full
             if bpy.context.view_layer.objects.active else None,
             "mode": bpy.context.mode}
    return state


def differences(before, after):
    """Human-readable list of what changed (empty when nothing did)."""
    out = []
    for key in ("objects", "selected", "active", "mode"):
        if before[key] != after[key]:
            out.append(f"{key}: {before[key]!r} -> {after[key]!r}")
    for name in sorted(set(before["meshes"]) | set(after["meshes"])):
        a, b = before["meshes"].get(name), after["meshes"].get(name)
        if a != b:
            if a is None or b is None:
                out.append(f"mesh {name}: {'added' if a is None else 'removed'}")
                continue
            for k in a:
                if a[k] != b[k]:
                    if k == "attributes":
                        changed = sorted(n for n in set(a[k]) | set(b[k]) if a[k].get(n) != b[k].get(n))
                        out.append(f"mesh {name}: attributes changed: {changed}")
                    else:
                        out.append(f"mesh {name}: {k} {a[k]!r} -> {b[k]!r}")
    return out
