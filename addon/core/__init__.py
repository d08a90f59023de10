# SPDX-License-Identifier: GPL-3.0-or-later
"""Pure numpy logic of the add-on: no bpy here, so it is testable and reusable on its own."""
