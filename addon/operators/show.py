# SPDX-License-Identifier: GPL-3.0-or-later
"""sightline.show_attribute: display a baked color attribute in the viewport."""
import bpy
from bpy.props import StringProperty


class SIGHTLINE_OT_show_attribute(bpy.types.Operator):
    """Make the baked attribute active and show it in Solid shading with Attribute color"""
    bl_idname = "sightline.show_attribute"
    bl_label = "Show Baked Attribute"
    bl_options = {"REGISTER", "UNDO"}

    attribute: StringProperty(name="Attribute", default="")

    @classmethod
    def poll(cls, context):
        if context.scene is None:
            return False
        return True

    def execute(self, context):
        name = self.attribute or context.scene.sightline.last_attribute
        if not name:
            self.report({"ERROR"}, "Nothing baked yet: bake light or camera visibility first")
            return {"CANCELLED"}
        shown = 0
        for ob in context.selected_objects or context.scene.objects:
            if ob.type != "MESH" or name not in ob.data.color_attributes:
                continue
            colors = ob.data.color_attributes
            colors.active_color = colors[name]
            shown += 1
        if not shown:
            self.report({"ERROR"}, f"No selected mesh has a color attribute {name!r}")
            return {"CANCELLED"}
        screen = context.screen
        for area in (screen.areas if screen else ()):
            if area.type == "VIEW_3D":
                for space in area.spaces:
                    if space.type == "VIEW_3D":
                        space.shading.type = "SOLID"
                        space.shading.color_type = "VERTEX"
                area.tag_redraw()
        # Also the scene's own display setting, which is what background sessions and renders
        # with Workbench use.
        context.scene.display.shading.type = "SOLID"
        context.scene.display.shading.color_type = "VERTEX"
        self.report({"INFO"}, f"Showing {name!r} on {shown} mesh(es)")
        return {"FINISHED"}


CLASSES = (SIGHTLINE_OT_show_attribute,)
