# SPDX-License-Identifier: GPL-3.0-or-later
"""Sightline's Blender side: settings, operators, sidebar panel and the CLI command."""
from . import cli, operators, panel, properties

MODULES = (properties, operators, panel, cli)


def register():
    for module in MODULES:
        module.register()


def unregister():
    for module in reversed(MODULES):
        module.unregister()
