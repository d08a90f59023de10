# SPDX-License-Identifier: GPL-3.0-or-later
"""A bake job built from the installed add-on's own parts, as the operator's make_job builds
it, so a test can run, cancel or stop it between compute and apply."""
import importlib

import bpy

from addon_env import MODULE


def light_job(samples):
    """The light bake's job for the current selection, built from the add-on's own parts as
    the operator's make_job builds it, so a test can stop it between compute and apply."""
    export = importlib.import_module(MODULE + ".addon.export")
    visibility = importlib.import_module(MODULE + ".addon.core.visibility")
    bake_mod = importlib.import_module(MODULE + ".addon.operators.bake")
    receivers_mod = importlib.import_module(MODULE + ".addon.operators.receivers")
    lights_mod = importlib.import_module(MODULE + ".addon.scene_lights")
    depsgraph = bpy.context.evaluated_depsgraph_get()
    geometry = export.export_scene(bpy.context, "shadow", depsgraph=depsgraph)
    receivers = receivers_mod.Receivers(bpy.context, depsgraph, "LightVisibility", geometry)
    lights, _ = lights_mod.shadow_lights(bpy.context, depsgraph)

    def run(tree, job):
        return visibility.light_visibility(tree, receivers.points, receivers.normals, lights, samples,
                                           tracker=job.tracker)

    total = visibility.light_ray_count(len(receivers), lights, samples)
    return bake_mod.BakeJob(geometry, receivers, "LightVisibility", "POINT", {}, "normal", total,
                            "Light visibility", run)
