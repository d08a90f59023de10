# SPDX-License-Identifier: GPL-3.0-or-later
"""The add-on's operators."""
import bpy

from . import bake, cast, compare, show

CLASSES = (*bake.CLASSES, *cast.CLASSES, *compare.CLASSES, *show.CLASSES)


# Blender's own helper: registers in order, unregisters in reverse.
register, unregister = bpy.utils.register_classes_factory(CLASSES)
