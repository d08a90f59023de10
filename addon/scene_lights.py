# SPDX-License-Identifier: GPL-3.0-or-later
"""Shadow-casting lights of the evaluated scene, as core.lights.LightParams."""
import numpy as np

from .core.lights import LightParams
from .export import _render_collections, _renders


def shadow_lights(context, depsgraph, selected_only=False):
    """(lights, skipped): render-visible lights with use_shadow, instances included.
    skipped maps a light name to the reason it was left out."""
    collections = _render_collections(depsgraph.view_layer)
    lights, skipped = [], {}
    for inst in depsgraph.object_instances:
        ob = inst.object
        if ob.type != "LIGHT":
            continue
        original = ob.original
        name = original.name
        reason = None if inst.is_instance else _renders(original, collections)
        if reason is None and selected_only and not inst.is_instance and not original.select_get():
            reason = "not selected"
        data = ob.data
        if reason is None and not data.use_shadow:
            reason = "use_shadow is off"
        if reason is None and data.type not in ("POINT", "SPOT", "SUN", "AREA"):
            reason = f"type {data.type} is not supported"
        if reason:
            skipped[name] = reason
            continue
        m = tuple(map(tuple, np.array(inst.matrix_world, dtype=np.float64)))
        kwargs = dict(type=data.type, matrix_world=m, name=name)
        if data.type in ("POINT", "SPOT"):
            kwargs["radius"] = float(data.shadow_soft_size)
        if data.type == "SPOT":
            kwargs.update(spot_size=float(data.spot_size), spot_blend=float(data.spot_blend))
        if data.type == "SUN":
            kwargs["angle"] = float(data.angle)
        if data.type == "AREA":
            kwargs.update(shape=data.shape, size=float(data.size), size_y=float(data.size_y))
        lights.append(LightParams(**kwargs))
    return lights, skipped
