# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender's entry point for the Sightline extension: everything lives in the `addon` package.

The import happens inside the functions so that importing this file outside Blender (pytest
probes the repository root as a package, since this file is there) never pulls in bpy.
"""


def register():
    from .addon import register as register_addon
    register_addon()


def unregister():
    from .addon import unregister as unregister_addon
    unregister_addon()
