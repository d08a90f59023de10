# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender's entry point for the Sightline extension: everything lives in the `addon` package."""
from .addon import register, unregister  # noqa: F401
