# SPDX-License-Identifier: GPL-3.0-or-later
"""sightline.compare_with_embree: the headless test mode (same rays, both engines)."""
import json
import os

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty

from .. import engine
from ..core import camera as cam
from ..core import compare
from ..core import visibility
from ..core.offset import magnitude_of
from ..export import camera_params, export_scene
from ..properties import ALGORITHM_ITEMS, EXACT_EDGES_DESCRIPTION
from ..scene_lights import shadow_lights
from .common import Job, JobOperator, UserError, not_running, option, ray_options, record_summary

MAX_RECEIVERS = 200_000
# At most this many shadow rays (samples x lights per receiver): both engines trace them, five
# times each by default, and they are held at once (28 bytes each). Without it 200k receivers
# at the 1,024 samples the operator allows, for two lights, would be 410M rays and 11 GB.
MAX_SHADOW_RAYS = 1 << 22


def shadow_batch(geometry, lights, samples, seed=0, max_receivers=MAX_RECEIVERS):
    """Shadow rays from the scene's own vertices (every k-th past max_receivers, or past what
    MAX_SHADOW_RAYS allows at these samples and lights) to each light, with origins already
    offset so that both engines start at t = 0: (origins, directions, tmax)."""
    if not lights or not len(geometry.vertices):
        return None
    max_receivers = max(1, min(max_receivers, MAX_SHADOW_RAYS // (samples * len(lights))))
    normals = compare.vertex_normals(geometry.vertices, geometry.triangles)
    used = np.linalg.norm(normals, axis=1) > 0
    idx = np.nonzero(used)[0]
    if idx.size > max_receivers:
        idx = idx[:: int(np.ceil(idx.size / max_receivers))]
    p = geometry.vertices[idx].astype(np.float64)
    n = normals[idx]
    magnitude = magnitude_of(geometry.vertices)
    # The light bake's own rays from these receivers ("normal" offset, so both engines start
    # at t = 0): the rays compared are the rays a bake traces.
    batches = [visibility.light_batch(light, k, p, n, samples, seed, "normal", magnitude)[3]
               for k, light in enumerate(lights)]
    return (np.concatenate([r.o for r in batches]), np.concatenate([r.d for r in batches]),
            np.concatenate([np.broadcast_to(r.tmax, (len(r),)) for r in batches]).astype(np.float32))


class CompareJob(Job):
    def __init__(self, cam_geometry, cam_rays, shadow_geometry, shadow_rays, algorithm, repeats, report_path,
                 tree_options=None):
        total = (len(cam_rays[0]) if cam_rays else 0) + (len(shadow_rays[0]) if shadow_rays else 0)
        super().__init__(total)
        self.parts = [(cam_geometry, cam_rays, None), (shadow_geometry, None, shadow_rays)]
        self.algorithm, self.repeats, self.report_path = algorithm, repeats, report_path
        self.tree_options = dict(tree_options or {})
        self.report = None

    def compute(self):
        compare.load_embreex()
        reports = []
        for geometry, camera_rays, shadow in self.parts:
            if camera_rays is None and shadow is None:
                continue
            tree = engine.build_tree(geometry, **self.tree_options) or engine.EmptyTree(**self.tree_options)
            reports.append(compare.compare(tree, geometry.vertices, geometry.triangles, camera=camera_rays,
                                           shadow=shadow, algorithm=self.algorithm, repeats=self.repeats))
            self.tracker.base += reports[-1]["rays"]
        if not reports:
            raise ValueError("nothing to compare: the scene has neither an active camera nor shadow-casting lights")
        self.report = compare.merge(reports)

    def apply(self, context, operator):
        r = self.report
        if self.report_path:
            path = bpy.path.abspath(self.report_path)
            os.makedirs(os.path.dirname(os.path.abspath(path)) or ".", exist_ok=True)
            with open(path, "w") as f:
                json.dump(r, f, indent=2)
        summary = (f"Compare: {r['rays']} rays, {r['disagreements']} disagreements "
                   f"({r['disagreement_fraction']:.2e}); sightline {r['sightline_mrays_per_s']:.2f} Mrays/s, "
                   f"embreex {r['embreex_mrays_per_s']:.2f} Mrays/s (1 thread each)"
                   f"{'; sightline with exact edges' if r['exact_edges'] else ''}")
        record_summary(context, "Compare", r["rays"], r["sightline_mrays_per_s"], r["seconds"], summary,
                       disagreement=r["disagreement_fraction"], embreex_mrays=r["embreex_mrays_per_s"])
        operator.report({"INFO"}, summary)


class SIGHTLINE_OT_compare_with_embree(JobOperator, bpy.types.Operator):
    """Cast the same camera and light rays with sightline and embreex; report agreement and speed"""
    bl_idname = "sightline.compare_with_embree"
    bl_label = "Compare with Embree"
    bl_options = {"REGISTER", "UNDO"}

    report_path: StringProperty(name="Report", subtype="FILE_PATH", default="",
                                description="Write the JSON report here")
    samples: IntProperty(name="Samples per Light", default=4, min=1, max=1024)
    repeats: IntProperty(name="Timing Repeats", default=5, min=1, max=50)
    algorithm: EnumProperty(name="Traversal", items=ALGORITHM_ITEMS, default="TA_B")
    exact_edges: BoolProperty(name="Exact Edges", default=False, description=EXACT_EDGES_DESCRIPTION)

    @classmethod
    def poll(cls, context):
        return not_running(cls, context)

    def make_job(self, context):
        try:
            compare.load_embreex()
        except RuntimeError as ex:
            raise UserError(str(ex)) from None
        scene = context.scene
        depsgraph = context.evaluated_depsgraph_get()
        cam_geometry = cam_rays = None
        if scene.camera is not None:
            params = camera_params(scene, scene.camera)
            matrix = [list(row) for row in scene.camera.evaluated_get(depsgraph).matrix_world]
            cam_geometry = export_scene(context, "camera", params, matrix, depsgraph=depsgraph)
            cam_rays = cam.camera_rays(params, matrix)
        lights, _ = shadow_lights(context, depsgraph)
        shadow_geometry = export_scene(context, "shadow", depsgraph=depsgraph)
        shadow = shadow_batch(shadow_geometry, lights, self.samples)
        if cam_rays is None and shadow is None:
            raise UserError("Nothing to compare: no active camera and no shadow-casting lights")
        query, tree_options = ray_options(self, context)
        return CompareJob(cam_geometry, cam_rays, shadow_geometry, shadow, query["algorithm"], self.repeats,
                          option(self, context, "report_path"), tree_options)


CLASSES = (SIGHTLINE_OT_compare_with_embree,)
