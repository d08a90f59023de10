# SPDX-License-Identifier: GPL-3.0-or-later
"""A bake job made by the installed add-on, as the operator makes it, so a test can run,
cancel or stop it between compute and apply."""
import importlib

import bpy

from addon_env import MODULE


def light_job(samples, **options):
    """The light bake's job for the current selection, made by the add-on's own light_bake_job
    (as the operator makes it), so a test can stop it between compute and apply. options go
    to light_bake_job (method, cull, ...)."""
    bake_mod = importlib.import_module(MODULE + ".addon.operators.bake")
    lights_mod = importlib.import_module(MODULE + ".addon.scene_lights")
    depsgraph = bpy.context.evaluated_depsgraph_get()
    lights, _ = lights_mod.shadow_lights(bpy.context, depsgraph)
    return bake_mod.light_bake_job(bpy.context, depsgraph, "LightVisibility", samples, lights, **options)


def camera_job(**options):
    """The camera bake's job for the current selection, made by the add-on's camera_bake_job;
    options go to it (plan_before_export_rays, method, ...)."""
    bake_mod = importlib.import_module(MODULE + ".addon.operators.bake")
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return bake_mod.camera_bake_job(bpy.context, depsgraph, "CameraVisibility", **options)
