# SPDX-License-Identifier: GPL-3.0-or-later
"""The add-on's operators."""
import bpy

from . import bake, cast, compare, show

CLASSES = (*bake.CLASSES, *cast.CLASSES, *compare.CLASSES, *show.CLASSES)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
