# SPDX-License-Identifier: GPL-3.0-or-later
"""Where the add-on tests install the extension. Imported before bpy: Blender reads the
profile location (BLENDER_USER_RESOURCES) once, at start-up."""
import os
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PROFILE = tempfile.mkdtemp(prefix="sightline-profile-")
os.environ["BLENDER_USER_RESOURCES"] = PROFILE
REPO = "user_default"
MODULE = f"bl_ext.{REPO}.sightline"
