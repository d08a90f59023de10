# SPDX-License-Identifier: GPL-3.0-or-later
"""sightline.bake_light_visibility and sightline.bake_camera_visibility."""
import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty

from .. import engine
from ..core import visibility
from ..export import camera_params, scan_scene
from ..properties import ALGORITHM_ITEMS, DOMAIN_ITEMS, EXACT_EDGES_DESCRIPTION, LIGHTS_ITEMS, OFFSET_ITEMS
from ..scene_lights import shadow_lights
from .common import (Job, JobOperator, UserError, has_selected_mesh, not_running, not_running_with_camera,
                     option, ray_options, record_summary)
from .receivers import Receivers


class BakeJob(Job):
    """compute_fn(tree, job) -> values. ray_box_fn(job) returns a box holding every ray segment
    of the bake (or None): the tree then leaves out what no ray can reach. rays_meeting_fn(lo,
    hi) counts the rays that meet the scene's box: the tree is built for those. tree_options:
    engine.build_tree's (exact_edges)."""

    def __init__(self, geometry, receivers, attribute, domain, query, method, total_rays, kind, compute_fn,
                 ray_box_fn, rays_meeting_fn, tree_options=None):
        super().__init__(total_rays)
        self.geometry, self.receivers = geometry, receivers
        self.attribute, self.domain, self.query, self.method = attribute, domain, query, method
        self.kind, self._compute_fn, self._ray_box_fn = kind, compute_fn, ray_box_fn
        self._rays_meeting_fn = rays_meeting_fn
        self.tree_options = dict(tree_options or {})
        self.culled = 0
        self.expected_rays = total_rays
        self.values = None

    def compute(self):
        box = self._ray_box_fn(self)
        if self.geometry.triangle_count:
            v = self.geometry.vertices
            lo = [float(v[:, k].min()) for k in range(3)]  # per column: faster than axis 0
            hi = [float(v[:, k].max()) for k in range(3)]
            self.expected_rays = self._rays_meeting_fn(lo, hi)
        tree = engine.build_tree(self.geometry, progress=self.tracker.build_progress,
                                 expected_rays=self.expected_rays, ray_box=box, **self.tree_options)
        if tree is not None and box is not None:
            self.culled = int(tree.stats["culled_triangles"])
        tree = tree or engine.EmptyTree(**self.tree_options)
        self.edges = engine.exact_edges_note(tree)
        self.values = self._compute_fn(tree, self)

    def apply(self, context, operator):
        self.receivers.write(context, self.attribute, self.values, self.domain)
        t = self.tracker
        lit = float(self.values.mean()) if len(self.values) else 0.0
        culled = f"; {self.culled} triangles no ray could reach left out" if self.culled else ""
        summary = (f"{self.kind}: {len(self.receivers)} vertices on {len(self.receivers.names)} meshes, "
                   f"{t.rays} rays, {t.mrays_per_s:.2f} Mrays/s, mean {lit:.3f}{self.edges}; "
                   f"scene {self.geometry.summary()}{culled}")
        record_summary(context, self.kind, t.rays, t.mrays_per_s, t.seconds, summary, attribute=self.attribute)
        operator.report({"INFO"}, summary)


# Camera bakes of up to this many rays make them on the main thread, before the export, so
# that the export reads no triangles of objects out of every ray's reach (on the bench scene,
# the receiver grid: 0.02 s of the bake's 0.11 s). Larger ones would hold up the UI for longer
# than the export itself: they make their rays on the worker, and the tree leaves out the
# same triangles one by one (ray_box). A light bake needs no rays for its box
# (visibility.light_reach_box) and makes them on the worker whatever their number.
PLAN_BEFORE_EXPORT_RAYS = 1 << 21


def _planned_job(scan, receivers, total, make_plan, trace, kind, attribute, domain, query, method,
                 plan_before_export_rays=0, reach=None, tree_options=None):
    """A BakeJob whose plan (make_plan() -> a plan with rays_meeting(), and box() unless reach
    is given) comes before the tree, so that the tree leaves out what no ray can reach, and for
    small enough bakes before the export too. reach: for a bake whose box is known before its
    rays (the light bake's), reach() gives it, or None for no box; the export then leaves out
    what it does not hold, and the plan is made on the worker.
    trace(tree, plan, geometry, job) -> values."""
    plan = {}
    known = reach() if reach is not None else None
    if reach is not None:
        geometry = scan.export(ray_box=known)
    elif total <= plan_before_export_rays:
        plan["rays"] = make_plan()
        geometry = scan.export(ray_box=plan["rays"].box())
    else:
        geometry = scan.export()
    receivers.link(geometry)

    def ray_box(job):
        if "rays" not in plan:
            plan["rays"] = make_plan()
        return known if reach is not None else plan["rays"].box()

    def run(tree, job):
        return trace(tree, plan["rays"], geometry, job)

    def rays_meeting(lo, hi):
        # A bake's rays mostly pass by the occluders (on the bench scene 30k of 100k meet the
        # monkey's box), and a tree built for every ray took 0.034 s against 0.021 s (the
        # trace, 3 to 4 ms, alike). At least 1: a tree for 0 rays is the full tree.
        return max(1, plan["rays"].rays_meeting(lo, hi))

    return BakeJob(geometry, receivers, attribute, domain, query, method, total, kind, run,
                   ray_box_fn=ray_box, rays_meeting_fn=rays_meeting, tree_options=tree_options)


def light_bake_job(context, depsgraph, attribute, samples, lights, domain="POINT", seed=0, method="normal",
                   query=None, cull=True, tree_options=None):
    """The light bake's job for the selected meshes (main thread: exports and reads them).
    cull: leave out of the export and of the tree what no ray can reach (False exports and
    builds over everything, for comparison). query: the traces' options (algorithm);
    tree_options: the tree's (exact_edges)."""
    query = query or {}
    scan = scan_scene(context, "shadow", depsgraph=depsgraph)
    receivers = Receivers(context, depsgraph, attribute)

    def make_plan():  # the rays themselves are made as they are traced
        return visibility.plan_light_rays(receivers.points, receivers.normals, lights, samples, seed=seed,
                                          method=method, magnitude=scan.magnitude)

    def trace(tree, plan, geometry, job):
        # The rays are made in Python, which no native call interrupts: Esc stops it between batches.
        return visibility.trace_light_plan(tree, plan, receiver_ids=receivers.ids, triangles=geometry.triangles,
                                           tracker=job.tracker, stop=job.stop_if_cancelled, **query)

    def reach():
        if not cull:
            return None
        return visibility.light_reach_box(receivers.points, receivers.normals, lights, method=method,
                                          magnitude=scan.magnitude)

    total = visibility.light_ray_count(len(receivers), lights, samples)
    return _planned_job(scan, receivers, total, make_plan, trace, "Light visibility", attribute, domain, query,
                        method, reach=reach, tree_options=tree_options)


def camera_bake_job(context, depsgraph, attribute, domain="POINT", method="normal", query=None,
                    plan_before_export_rays=PLAN_BEFORE_EXPORT_RAYS, tree_options=None):
    """The camera bake's job for the selected meshes (main thread: exports and reads them);
    query and tree_options as light_bake_job's."""
    query = query or {}
    scene = context.scene
    params = camera_params(scene, scene.camera)
    matrix = [list(row) for row in scene.camera.evaluated_get(depsgraph).matrix_world]
    scan = scan_scene(context, "camera", params, matrix, depsgraph=depsgraph)
    receivers = Receivers(context, depsgraph, attribute)

    def make_plan():
        return visibility.plan_camera_rays(receivers.points, receivers.normals, params, matrix, method=method,
                                           magnitude=scan.magnitude)

    def trace(tree, plan, geometry, job):
        return visibility.trace_camera_plan(tree, plan, receiver_ids=receivers.ids, triangles=geometry.triangles,
                                            tracker=job.tracker, **query)

    return _planned_job(scan, receivers, len(receivers), make_plan, trace, "Camera visibility", attribute, domain,
                        query, method, plan_before_export_rays, tree_options=tree_options)


def _method(operator, context):
    return option(operator, context, "offset").lower()


class SIGHTLINE_OT_bake_light_visibility(JobOperator, bpy.types.Operator):
    """Bake the fraction of light samples that reach each vertex into a color attribute"""
    bl_idname = "sightline.bake_light_visibility"
    bl_label = "Bake Light Visibility"
    bl_options = {"REGISTER", "UNDO"}

    attribute: StringProperty(name="Attribute", default="LightVisibility")
    samples: IntProperty(name="Samples per Light", default=16, min=1, max=4096)
    lights: EnumProperty(name="Lights", items=LIGHTS_ITEMS, default="ALL")
    domain: EnumProperty(name="Domain", items=DOMAIN_ITEMS, default="POINT")
    algorithm: EnumProperty(name="Traversal", items=ALGORITHM_ITEMS, default="TA_B")
    exact_edges: BoolProperty(name="Exact Edges", default=False, description=EXACT_EDGES_DESCRIPTION)
    offset: EnumProperty(name="Ray Offset", items=OFFSET_ITEMS, default="NORMAL")
    seed: IntProperty(name="Seed", default=0, min=0)

    @classmethod
    def poll(cls, context):
        return not_running(cls, context) and has_selected_mesh(cls, context)

    def make_job(self, context):
        attribute = option(self, context, "attribute", "light_attribute")
        samples = option(self, context, "samples")
        depsgraph = context.evaluated_depsgraph_get()
        lights, skipped = shadow_lights(context, depsgraph, option(self, context, "lights") == "SELECTED")
        if not lights:
            why = "; ".join(f"{k}: {v}" for k, v in skipped.items()) or "the scene has none"
            raise UserError(f"No shadow-casting lights to bake ({why})")
        query, tree_options = ray_options(self, context)
        return light_bake_job(context, depsgraph, attribute, samples, lights, option(self, context, "domain"),
                              option(self, context, "seed"), _method(self, context), query,
                              tree_options=tree_options)


class SIGHTLINE_OT_bake_camera_visibility(JobOperator, bpy.types.Operator):
    """Bake 1 where a vertex is in the active camera's frame with a clear line of sight, else 0"""
    bl_idname = "sightline.bake_camera_visibility"
    bl_label = "Bake Camera Visibility"
    bl_options = {"REGISTER", "UNDO"}

    attribute: StringProperty(name="Attribute", default="CameraVisibility")
    domain: EnumProperty(name="Domain", items=DOMAIN_ITEMS, default="POINT")
    algorithm: EnumProperty(name="Traversal", items=ALGORITHM_ITEMS, default="TA_B")
    exact_edges: BoolProperty(name="Exact Edges", default=False, description=EXACT_EDGES_DESCRIPTION)
    offset: EnumProperty(name="Ray Offset", items=OFFSET_ITEMS, default="NORMAL")

    @classmethod
    def poll(cls, context):
        return not_running_with_camera(cls, context) and has_selected_mesh(cls, context)

    def make_job(self, context):
        attribute = option(self, context, "attribute", "camera_attribute")
        query, tree_options = ray_options(self, context)
        return camera_bake_job(context, context.evaluated_depsgraph_get(), attribute, option(self, context, "domain"),
                               _method(self, context), query, tree_options=tree_options)


CLASSES = (SIGHTLINE_OT_bake_light_visibility, SIGHTLINE_OT_bake_camera_visibility)
