# SPDX-License-Identifier: GPL-3.0-or-later
"""A small Cycles CPU render that shows a baked color attribute as it is (emission, no lighting)."""
import bpy


def attribute_material(name, attribute, shadow_color=(0.05, 0.07, 0.16), lit_color=(1.0, 0.78, 0.42)):
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    attr = nodes.new("ShaderNodeVertexColor")
    attr.layer_name = attribute
    ramp = nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.elements[0].color = (*shadow_color, 1)
    ramp.color_ramp.elements[1].color = (*lit_color, 1)
    emit = nodes.new("ShaderNodeEmission")
    out = nodes.new("ShaderNodeOutputMaterial")
    links.new(attr.outputs["Color"], ramp.inputs["Fac"])
    links.new(ramp.outputs["Color"], emit.inputs["Color"])
    links.new(emit.outputs["Emission"], out.inputs["Surface"])
    return mat


def plain_material(name="Not baked", color=(0.45, 0.45, 0.45)):
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    emit = nodes.new("ShaderNodeEmission")
    emit.inputs["Color"].default_value = (*color, 1)
    links.new(emit.outputs["Emission"], nodes.new("ShaderNodeOutputMaterial").inputs["Surface"])
    return mat


def show_attribute_materials(attribute):
    """Baked meshes show `attribute`; meshes without it (instanced crates) are plain grey."""
    mat, plain = attribute_material(f"Show {attribute}", attribute), plain_material()
    for ob in bpy.data.objects:
        if ob.type == "MESH":
            ob.data.materials.clear()
            ob.data.materials.append(mat if attribute in ob.data.color_attributes else plain)


def render_attribute(scene, attribute, path, camera=None, samples=8, percentage=100):
    show_attribute_materials(attribute)
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.max_bounces = 0
    if scene.world is None:
        scene.world = bpy.data.worlds.new("World")
    scene.world.color = (0.0, 0.0, 0.0)
    scene.view_settings.view_transform = "Standard"
    scene.render.resolution_percentage = percentage
    s = scene.render.image_settings
    if hasattr(s, "media_type"):
        s.media_type = "IMAGE"
    s.file_format = "PNG"
    s.color_mode = "RGB"
    old_camera = scene.camera
    if camera is not None:
        scene.camera = camera
    scene.render.filepath = path
    scene.render.use_file_extension = False
    bpy.ops.render.render(write_still=True)
    scene.camera = old_camera
