# SPDX-License-Identifier: GPL-3.0-or-later
"""Draw the Sightline sidebar panel to PNG (through Cycles) or SVG, from the panel's own draw().

Without a window (the bpy module has none) Blender cannot screenshot its UI, so this runs the
panels' draw() against a recording layout and lays the recorded rows out in Blender's dark
theme. The text, values, buttons and progress bar are what draw() asked for; the look is an
approximation of Blender's widgets.

    python demo/panel_image.py out/demo.blend out/panel.png   (with the extension installed)
"""
import html
import sys


class Recorder:
    """Stands in for bpy.types.UILayout: records rows, returns nested recorders."""

    def __init__(self, rows, indent=0, heading=""):
        self.rows, self.indent = rows, indent
        self.use_property_split = False
        self.use_property_decorate = False
        self.enabled = True
        if heading:
            rows.append(("heading", indent, heading))

    def column(self, heading="", align=False):
        return Recorder(self.rows, self.indent, heading)

    row = column

    def box(self):
        self.rows.append(("box", self.indent, ""))
        return Recorder(self.rows, self.indent + 1)

    def prop(self, data, name, text=None):
        prop = data.bl_rna.properties[name]
        value = getattr(data, name)
        if prop.type == "BOOLEAN":  # a checkbox, as Blender draws one
            self.rows.append(("check", self.indent, (text or prop.name, bool(value))))
            return
        if prop.type == "ENUM":
            value = next(i.name for i in prop.enum_items if i.identifier == value)
        elif prop.type == "STRING":
            value = value or "(none)"
        self.rows.append(("prop", self.indent, (text or prop.name, str(value))))

    def operator(self, idname, icon="NONE", text=None):
        import bpy
        module, name = idname.split(".")
        label = text or getattr(getattr(bpy.ops, module), name).get_rna_type().name
        self.rows.append(("operator", self.indent, (label, self.enabled)))
        return _Props()

    def label(self, text="", icon="NONE"):
        self.rows.append(("label", self.indent, text))

    def progress(self, factor=0.0, type="BAR", text=""):
        self.rows.append(("progress", self.indent, (factor, text)))

    def separator(self):
        self.rows.append(("gap", self.indent, ""))


class _Props:
    def __setattr__(self, name, value):
        pass


def record(context):
    import bpy
    rows = []
    for panel_name, title in (("SIGHTLINE_PT_main", "Sightline"), ("SIGHTLINE_PT_last_run", "Last Run")):
        cls = bpy.types.Panel.bl_rna_get_subclass_py(panel_name)
        rows.append(("panel", 0, title))
        fake = type("FakePanel", (), {})()
        fake.layout = Recorder(rows)
        cls.draw(fake, context)
    return rows


def layout(columns, width=300, row_h=24):
    """Recorded rows of each column -> (primitives, width, height). A primitive is
    ("rect", x, y, w, h, color) or ("text", x, y, string, color, anchor, bold)."""
    prims, height = [], 0
    for col, (caption, rows) in enumerate(columns):
        x0 = 10 + col * (width + 20)
        y = 34
        prims.append(("text", x0, 20, caption, "#9a9a9a", "start", False))
        for kind, indent, payload in rows:
            x = x0 + 8 + 10 * indent
            w = width - 16 - 20 * indent
            if kind == "panel":
                prims.append(("rect", x0, y, width, row_h, "#3d3d3d"))
                prims.append(("text", x0 + 10, y + 16, "v  " + payload, "#ffffff", "start", True))
            elif kind == "heading":
                prims.append(("text", x, y + 16, payload, "#b0b0b0", "start", False))
            elif kind == "prop":
                name, value = payload
                split = x + w * 0.42
                prims.append(("text", split - 6, y + 16, name, "#c8c8c8", "end", False))
                prims.append(("rect", split, y + 3, x + w - split, row_h - 6, "#545454"))
                prims.append(("text", split + 8, y + 16, value, "#e6e6e6", "start", False))
            elif kind == "check":
                name, on = payload
                split = x + w * 0.42
                prims.append(("text", split - 6, y + 16, name, "#c8c8c8", "end", False))
                prims.append(("rect", split, y + 5, 14, 14, "#4772b3" if on else "#545454"))
                if on:  # the tick, as a square: the text objects' font has no check mark
                    prims.append(("rect", split + 4, y + 9, 6, 6, "#ffffff"))
            elif kind == "operator":
                label, enabled = payload
                prims.append(("rect", x, y + 2, w, row_h - 4, "#585858" if enabled else "#464646"))
                prims.append(("text", x + w / 2, y + 16, label, "#ffffff" if enabled else "#8a8a8a", "middle", False))
            elif kind == "label":
                prims.append(("text", x, y + 16, payload, "#e6e6e6", "start", False))
            elif kind == "progress":
                factor, text = payload
                prims.append(("rect", x, y + 3, w, row_h - 6, "#2b2b2b"))
                prims.append(("rect", x, y + 3, w * factor, row_h - 6, "#4772b3"))
                prims.append(("text", x + w / 2, y + 16, text, "#ffffff", "middle", False))
            elif kind == "box":
                y -= row_h
            y += row_h
        height = max(height, y + 10)
    return prims, 20 + len(columns) * (width + 20) - 20, height


def to_svg(columns):
    prims, total_w, height = layout(columns)
    font = 'font-family="DejaVu Sans, Arial, sans-serif" font-size="12"'
    parts = []
    for p in prims:
        if p[0] == "rect":
            _, x, y, w, h, color = p
            parts.append(f'<rect x="{x:.1f}" y="{y}" width="{w:.1f}" height="{h}" rx="4" fill="{color}"/>')
        else:
            _, x, y, text, color, anchor, bold = p
            weight = ' font-weight="bold"' if bold else ""
            parts.append(f'<text x="{x:.1f}" y="{y}" fill="{color}" text-anchor="{anchor}" {font}{weight}>'
                         f'{html.escape(text)}</text>')
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{total_w}" height="{height}" '
            f'viewBox="0 0 {total_w} {height}"><rect width="100%" height="100%" fill="#303030"/>'
            + "".join(parts) + "</svg>\n")


def _srgb(color):
    c = [int(color[i:i + 2], 16) / 255 for i in (1, 3, 5)]
    return [x / 12.92 if x <= 0.04045 else ((x + 0.055) / 1.055) ** 2.4 for x in c] + [1.0]


def to_png(columns, path):
    """The same primitives as flat emissive planes and text objects, rendered by Cycles (CPU)
    with an orthographic camera, one world unit per 100 pixels."""
    import bpy
    prims, total_w, height = layout(columns)
    scene = bpy.data.scenes.new("PanelPreview")
    materials = {}

    def material(color):
        if color not in materials:
            m = bpy.data.materials.new(f"ui {color}")
            m.use_nodes = True
            nt = m.node_tree
            nt.nodes.clear()
            e = nt.nodes.new("ShaderNodeEmission")
            e.inputs["Color"].default_value = _srgb(color)
            nt.links.new(e.outputs[0], nt.nodes.new("ShaderNodeOutputMaterial").inputs[0])
            materials[color] = m
        return materials[color]

    def add(ob, color, z):
        ob.data.materials.append(material(color))
        ob.location.z = z
        scene.collection.objects.link(ob)

    mesh = bpy.data.meshes.new("ui background")
    mesh.from_pydata([(0, 0, 0), (total_w / 100, 0, 0), (total_w / 100, -height / 100, 0), (0, -height / 100, 0)],
                     [], [(0, 1, 2, 3)])
    add(bpy.data.objects.new("ui background", mesh), "#303030", 0.0)
    for i, p in enumerate(prims):
        if p[0] == "rect":
            _, x, y, w, h, color = p
            if w <= 0:
                continue
            me = bpy.data.meshes.new(f"ui rect {i}")
            x0, y0, x1, y1 = x / 100, -y / 100, (x + w) / 100, -(y + h) / 100
            me.from_pydata([(x0, y0, 0), (x1, y0, 0), (x1, y1, 0), (x0, y1, 0)], [], [(0, 1, 2, 3)])
            add(bpy.data.objects.new(f"ui rect {i}", me), color, 0.01 + 0.001 * i)
        else:
            _, x, y, text, color, anchor, bold = p
            cu = bpy.data.curves.new(f"ui text {i}", "FONT")
            cu.body = text
            cu.size = 0.125
            cu.align_x = {"start": "LEFT", "middle": "CENTER", "end": "RIGHT"}[anchor]
            if bold:
                cu.offset = 0.002
            ob = bpy.data.objects.new(f"ui text {i}", cu)
            ob.location = (x / 100, -y / 100 + 0.005, 0)
            add(ob, color, 0.5)
    cam = bpy.data.objects.new("ui camera", bpy.data.cameras.new("ui camera"))
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = max(total_w, height) / 100
    cam.location = (total_w / 200, -height / 200, 5)
    scene.collection.objects.link(cam)
    scene.camera = cam
    r = scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = total_w, height, 100
    r.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 4
    scene.cycles.use_denoising = False
    scene.cycles.max_bounces = 0
    scene.view_settings.view_transform = "Standard"
    s = r.image_settings
    if hasattr(s, "media_type"):
        s.media_type = "IMAGE"
    s.file_format = "PNG"
    s.color_mode = "RGB"
    r.filepath = path
    r.use_file_extension = False
    bpy.ops.render.render(write_still=True, scene=scene.name)


def main(blend, out):
    import bpy
    bpy.ops.wm.open_mainfile(filepath=blend)
    context = bpy.context
    s = context.scene.sightline
    idle = record(context)
    s.running, s.progress, s.status = True, 0.42, "Bake Light Visibility"
    running = record(context)
    s.running, s.progress, s.status = False, 0.0, ""
    columns = [("After the demo's bakes", idle), ("While a bake runs (Esc cancels)", running)]
    if out.endswith(".png"):
        to_png(columns, out)
    else:
        with open(out, "w") as f:
            f.write(to_svg(columns))
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
