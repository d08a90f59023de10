# SPDX-License-Identifier: GPL-3.0-or-later
"""The "Sightline" tab in the 3D viewport sidebar."""
import bpy


class SIGHTLINE_PT_main(bpy.types.Panel):
    bl_label = "Sightline"
    bl_idname = "SIGHTLINE_PT_main"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Sightline"

    def draw(self, context):
        layout = self.layout
        s = context.scene.sightline
        layout.use_property_split = True
        layout.use_property_decorate = False

        col = layout.column(heading="Light")
        col.prop(s, "light_attribute", text="Attribute")
        col.prop(s, "samples")
        col.prop(s, "lights")
        col = layout.column(heading="Camera")
        col.prop(s, "camera_attribute", text="Attribute")
        col = layout.column(heading="Options")
        col.prop(s, "domain")
        col.prop(s, "algorithm")
        col.prop(s, "exact_edges")
        col.prop(s, "offset")
        col.prop(s, "seed")
        col = layout.column(heading="Output")
        col.prop(s, "image_path")
        col.prop(s, "report_path")

        if s.running:
            box = layout.box()
            box.progress(factor=s.progress, type="BAR", text=f"{s.status} {s.progress * 100:.0f}% (Esc cancels)")
        col = layout.column(align=True)
        col.enabled = not s.running
        col.operator("sightline.bake_light_visibility", icon="LIGHT")
        col.operator("sightline.bake_camera_visibility", icon="CAMERA_DATA")
        col.operator("sightline.cast_camera_rays", icon="RENDER_STILL")
        col.operator("sightline.compare_with_embree", icon="MODIFIER")
        layout.operator("sightline.show_attribute", icon="HIDE_OFF")


class SIGHTLINE_PT_last_run(bpy.types.Panel):
    bl_label = "Last Run"
    bl_idname = "SIGHTLINE_PT_last_run"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Sightline"
    bl_parent_id = "SIGHTLINE_PT_main"

    def draw(self, context):
        s = context.scene.sightline
        col = self.layout.column(align=True)
        if not s.last_operation:
            col.label(text="Nothing run yet")
            return
        col.label(text=s.last_operation)
        col.label(text=f"Rays: {s.last_rays:,}")
        col.label(text=f"Speed: {s.last_mrays_per_s:.2f} Mrays/s")
        if s.last_disagreement >= 0:
            col.label(text=f"embreex: {s.last_embreex_mrays_per_s:.2f} Mrays/s")
            col.label(text=f"Disagreement: {s.last_disagreement:.2e}")
        col.label(text=f"Time: {s.last_seconds:.2f} s")


CLASSES = (SIGHTLINE_PT_main, SIGHTLINE_PT_last_run)


# Blender's own helper: registers in order, unregisters in reverse.
register, unregister = bpy.utils.register_classes_factory(CLASSES)
