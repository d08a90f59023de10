# SPDX-License-Identifier: GPL-3.0-or-later
"""sightline.cast_camera_rays: one closest-hit ray per render pixel -> an image."""
import os

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, StringProperty

from .. import engine
from ..core import visibility
from ..export import camera_params, export_scene
from ..properties import ALGORITHM_ITEMS, EXACT_EDGES_DESCRIPTION
from .common import Job, JobOperator, UserError, not_running_with_camera, option, ray_options, record_summary

IMAGE_NAME = "Sightline Camera"
FILE_KINDS = (".exr", ".npz")


def store_image(name, depth, obj, names):
    """Float image: R = depth along the view axis (0 on a miss), G = object index + 1 (0 on a
    miss), B = 1 on a hit, A = 1. The object names are in the image's "sightline_objects"."""
    h, w = depth.shape
    image = bpy.data.images.get(name)
    if image is not None and (image.size[0] != w or image.size[1] != h or not image.is_float):
        bpy.data.images.remove(image)
        image = None
    if image is None:
        image = bpy.data.images.new(name, w, h, alpha=True, float_buffer=True)
    image.colorspace_settings.is_data = True
    hit = obj >= 0
    rgba = np.empty((h, w, 4), np.float32)
    rgba[..., 0] = np.where(hit, depth, 0.0)
    rgba[..., 1] = obj + 1
    rgba[..., 2] = hit
    rgba[..., 3] = 1.0
    image.pixels.foreach_set(rgba.ravel())
    image["sightline_objects"] = "\n".join(names)
    image.update()
    return image


def save_result(path, image, depth, obj, names):
    path = bpy.path.abspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext not in FILE_KINDS:
        raise UserError(f"image file must end in {' or '.join(FILE_KINDS)}, got {path!r}")
    os.makedirs(os.path.dirname(os.path.abspath(path)) or ".", exist_ok=True)
    if ext == ".npz":
        np.savez_compressed(path, depth=depth, object=obj, objects=np.array(names, dtype=object).astype(str))
    else:
        image.filepath_raw = path
        image.file_format = "OPEN_EXR"
        image.save()
    return path


class CastJob(Job):
    def __init__(self, geometry, params, matrix, query, tree_options=None):
        w, h = params.size
        super().__init__(w * h)
        self.geometry, self.params, self.matrix, self.query = geometry, params, matrix, query
        self.tree_options = dict(tree_options or {})

    def compute(self):
        tree = (engine.build_tree(self.geometry, expected_rays=self.tracker.total, **self.tree_options)
                or engine.EmptyTree(**self.tree_options))
        self.edges = engine.exact_edges_note(tree)
        self.depth, self.obj, _ = visibility.cast_camera(tree, self.params, self.matrix,
                                                         self.geometry.triangle_object, tracker=self.tracker,
                                                         **self.query)

    def apply(self, context, operator):
        image = store_image(IMAGE_NAME, self.depth, self.obj, self.geometry.objects)
        path = option(operator, context, "image_path")
        saved = f", saved {save_result(path, image, self.depth, self.obj, self.geometry.objects)}" if path else ""
        t = self.tracker
        w, h = self.params.size
        summary = (f"Camera rays: {w}x{h}, {int((self.obj >= 0).sum())} hits, {t.mrays_per_s:.2f} Mrays/s{self.edges}; "
                   f"image {image.name!r}{saved}; scene {self.geometry.summary()}")
        record_summary(context, "Camera rays", t.rays, t.mrays_per_s, t.seconds, summary)
        operator.report({"INFO"}, summary)


class SIGHTLINE_OT_cast_camera_rays(JobOperator, bpy.types.Operator):
    """Cast one ray per render pixel from the active camera: depth, object index and hit image"""
    bl_idname = "sightline.cast_camera_rays"
    bl_label = "Cast Camera Rays"
    bl_options = {"REGISTER", "UNDO"}

    image_path: StringProperty(name="Image File", subtype="FILE_PATH", default="",
                               description="Also save the result here (.exr image or .npz arrays)")
    algorithm: EnumProperty(name="Traversal", items=ALGORITHM_ITEMS, default="TA_B")
    exact_edges: BoolProperty(name="Exact Edges", default=False, description=EXACT_EDGES_DESCRIPTION)

    @classmethod
    def poll(cls, context):
        return not_running_with_camera(cls, context)

    def make_job(self, context):
        scene = context.scene
        path = option(self, context, "image_path")
        if path and os.path.splitext(path)[1].lower() not in FILE_KINDS:
            raise UserError(f"image file must end in {' or '.join(FILE_KINDS)}, got {path!r}")
        depsgraph = context.evaluated_depsgraph_get()
        params = camera_params(scene, scene.camera)
        matrix = [list(row) for row in scene.camera.evaluated_get(depsgraph).matrix_world]
        geometry = export_scene(context, "camera", params, matrix, depsgraph=depsgraph)
        return CastJob(geometry, params, matrix, *ray_options(self, context))


CLASSES = (SIGHTLINE_OT_cast_camera_rays,)
