# SPDX-License-Identifier: GPL-3.0-or-later
"""Scene settings of the panel, and the state of the running job and the last run."""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

ALGORITHM_ITEMS = [
    ("TA_B", "TA_B", "Havran's traversal: exact on split planes (recommended)"),
    ("TA_A", "TA_A", "Classic recursive traversal, the baseline"),
]
LIGHTS_ITEMS = [
    ("ALL", "All Lights", "Every render-visible light that casts shadows"),
    ("SELECTED", "Selected Lights", "Only selected lights"),
]
DOMAIN_ITEMS = [
    ("POINT", "Vertex", "One color per vertex"),
    ("CORNER", "Face Corner", "One color per face corner (each corner takes its vertex's value)"),
]
# What exact edges cost, by scene, in the bench (bench/README.md); the panel's tooltip and the
# command line's help both quote it.
EXACT_EDGES_COST = "1.05 to 1.4 times the trace time"
EXACT_EDGES_DESCRIPTION = (
    "Decide hit or miss in exact arithmetic where float rounding could put a ray on the wrong side of a "
    f"triangle's edge (a ray grazing an edge within a fraction of a float step); {EXACT_EDGES_COST}")
OFFSET_ITEMS = [
    ("NORMAL", "Normal Offset", "Move ray origins off the surface along the normal, scaled to "
     "the coordinates' magnitude (robust at any scale)"),
    ("EPSILON", "Fixed Epsilon", "Start shadow rays a fixed distance of 1e-4 from the surface"),
    ("SKIP", "Skip Own Faces", "Ignore hits on the faces around the ray's own vertex"),
]


class SightlineSettings(bpy.types.PropertyGroup):
    light_attribute: StringProperty(name="Light Attribute", default="LightVisibility")
    camera_attribute: StringProperty(name="Camera Attribute", default="CameraVisibility")
    samples: IntProperty(name="Samples per Light", default=16, min=1, soft_max=256, max=4096)
    lights: EnumProperty(name="Lights", items=LIGHTS_ITEMS, default="ALL")
    domain: EnumProperty(name="Domain", items=DOMAIN_ITEMS, default="POINT")
    algorithm: EnumProperty(name="Traversal", items=ALGORITHM_ITEMS, default="TA_B")
    exact_edges: BoolProperty(name="Exact Edges", default=False, description=EXACT_EDGES_DESCRIPTION)
    offset: EnumProperty(name="Ray Offset", items=OFFSET_ITEMS, default="NORMAL")
    seed: IntProperty(name="Seed", default=0, min=0)
    image_path: StringProperty(name="Image File", subtype="FILE_PATH", default="",
                               description="Where cast_camera_rays saves its image (empty: keep in Blender)")
    report_path: StringProperty(name="Report", subtype="FILE_PATH", default="",
                                description="JSON report of the embreex comparison (empty: none)")

    # Running job (set by the modal operators) and the last run's summary.
    running: BoolProperty(default=False, options={"SKIP_SAVE"})
    progress: FloatProperty(default=0.0, min=0.0, max=1.0, subtype="FACTOR", options={"SKIP_SAVE"})
    status: StringProperty(default="", options={"SKIP_SAVE"})
    last_operation: StringProperty(default="")
    last_rays: IntProperty(default=0)
    last_mrays_per_s: FloatProperty(default=0.0)
    last_seconds: FloatProperty(default=0.0)
    last_disagreement: FloatProperty(default=-1.0, description="-1 when not compared")
    last_embreex_mrays_per_s: FloatProperty(default=0.0)
    last_summary: StringProperty(default="")
    last_attribute: StringProperty(default="")


CLASSES = (SightlineSettings,)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.sightline = bpy.props.PointerProperty(type=SightlineSettings)


def unregister():
    del bpy.types.Scene.sightline
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
