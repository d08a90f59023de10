# SPDX-License-Identifier: GPL-3.0-or-later
"""Depsgraph -> flat triangle arrays for sightline_kd, holding only what a query can hit.

The evaluated depsgraph of a window is in viewport mode, so render visibility (hide_render,
collections disabled for render) is filtered here. Instances (collection and geometry-nodes)
come with their own world matrices; meshes are read once per datablock.
"""
import time
from dataclasses import dataclass, field

import numpy as np

from .core import camera as cam
from .core.offset import magnitude_of

MESH_LIKE = {"MESH", "CURVE", "SURFACE", "FONT", "META", "CURVES_LEGACY"}
PURPOSES = ("shadow", "camera")


@dataclass
class SceneGeometry:
    vertices: np.ndarray                 # (N,3) float32, world space
    triangles: np.ndarray                # (M,3) int32
    triangle_object: np.ndarray          # (M,) int32 index into `objects`
    objects: list                        # names, one per exported object or instance
    vertex_base: dict                    # original object name -> first vertex (non-instances)
    skipped: dict = field(default_factory=dict)   # reason -> count
    seconds: float = 0.0

    @property
    def triangle_count(self):
        return len(self.triangles)

    def summary(self):
        skipped = ", ".join(f"{n} {reason}" for reason, n in sorted(self.skipped.items())) or "none"
        return (f"{len(self.objects)} objects, {self.triangle_count} triangles used; skipped: {skipped}")


def _render_collections(view_layer):
    """Names of collections whose objects can render: not excluded, not hidden for render,
    and the same for every parent."""
    enabled = set()

    def walk(layer_collection, parent_ok):
        ok = parent_ok and not layer_collection.exclude and not layer_collection.collection.hide_render
        if ok:
            enabled.add(layer_collection.collection.name)
        for child in layer_collection.children:
            walk(child, ok)

    walk(view_layer.layer_collection, True)
    return enabled


def _renders(obj, collections):
    if obj.hide_render:
        return "hidden for render"
    if obj.users_collection and not any(c.name in collections for c in obj.users_collection):
        return "in a collection excluded or disabled for render"
    return None


def mesh_positions(mesh):
    """Vertex positions (n,3) float32 of a mesh, with foreach_get."""
    n = len(mesh.vertices)
    pos = np.empty(n * 3, np.float32)
    if n:
        mesh.attributes["position"].data.foreach_get("vector", pos)
    return pos.reshape(n, 3)


def mesh_triangles(mesh):
    """Loop triangles (m,3) int32 of a mesh, with foreach_get."""
    tris = mesh.loop_triangles
    tri = np.empty(len(tris) * 3, np.int32)
    if len(tris):
        tris.foreach_get("vertices", tri)
    return tri.reshape(-1, 3)


def vertex_normals(mesh):
    n = len(mesh.vertices)
    out = np.empty(n * 3, np.float32)
    if n:
        mesh.vertex_normals.foreach_get("vector", out)
    return out.reshape(n, 3)


def _local_bounds_corners(pos):
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])], np.float64)


def export_scene(context, purpose, camera_params=None, camera_matrix=None, depsgraph=None):
    """Export the render-visible geometry for shadow rays or camera rays.

    purpose "shadow" keeps objects with visible_shadow; "camera" keeps objects with
    visible_camera and, given camera_params and camera_matrix, skips objects entirely outside
    the frustum.
    """
    return scan_scene(context, purpose, camera_params, camera_matrix, depsgraph).export()


def _world_bounds_miss(world, ray_box):
    """True when an object's world vertices lie wholly outside the box (lo, hi) on some axis:
    every one of its triangles then misses every ray segment inside the box."""
    lo, hi = (np.asarray(b, np.float64) for b in ray_box)
    for k in range(3):  # per column: numpy's (n,3) axis reductions are slow
        column = world[:, k]
        if column.min() > hi[k] or column.max() < lo[k]:
            return True
    return False


class SceneScan:
    """The render-visible objects of a scene with their world vertices, before their triangles
    are read (reading a mesh's triangles costs about 20 times its positions).

    magnitude: the largest absolute world coordinate over them (offset.magnitude_of of the
    vertices export() would give without a ray box), so rays can be made first. export(ray_box)
    then reads triangles only for objects that can meet a segment inside the box."""

    def __init__(self, parts, skipped, seconds):
        # parts: [name, instanced, original name, world (n,3) float32, triangles, or a reader]
        self._parts, self._skipped, self._seconds = parts, skipped, seconds
        self.magnitude = magnitude_of_parts(parts)

    def export(self, ray_box=None):
        start = time.perf_counter()
        skipped = dict(self._skipped)
        parts_v, parts_t, parts_o = [], [], []
        objects, vertex_base = [], {}
        offset = 0
        for name, instanced, original_name, world, triangles in self._parts:
            if ray_box is not None and _world_bounds_miss(world, ray_box):
                skipped["out of every ray's reach"] = skipped.get("out of every ray's reach", 0) + 1
                continue
            tri = triangles() if callable(triangles) else triangles
            index = len(objects)
            objects.append(name)
            if not instanced:
                vertex_base[original_name] = offset
            parts_v.append(world)
            parts_t.append(tri + np.int32(offset))
            parts_o.append(np.full(len(tri), index, np.int32))
            offset += len(world)
        if parts_v:
            vertices = np.concatenate(parts_v)
            triangles = np.concatenate(parts_t).astype(np.int32, copy=False)
            triangle_object = np.concatenate(parts_o)
        else:
            vertices = np.zeros((0, 3), np.float32)
            triangles = np.zeros((0, 3), np.int32)
            triangle_object = np.zeros(0, np.int32)
        return SceneGeometry(vertices, triangles, triangle_object, objects, vertex_base, skipped,
                             self._seconds + time.perf_counter() - start)


def magnitude_of_parts(parts):
    """offset.magnitude_of over every part's world vertices, from each part's largest absolute
    coordinate (per column: numpy's (n,3) reductions are slow) instead of one concatenation."""
    largest = [float(np.abs(world[:, k]).max()) for _, _, _, world, _ in parts if len(world) for k in range(3)]
    return magnitude_of(largest)


def scan_scene(context, purpose, camera_params=None, camera_matrix=None, depsgraph=None):
    """The SceneScan of export_scene's objects (same arguments); triangles of objects that are
    not instances are read only when export() keeps them."""
    if purpose not in PURPOSES:
        raise ValueError(f"purpose must be one of {PURPOSES}, got {purpose!r}")
    start = time.perf_counter()
    depsgraph = depsgraph or context.evaluated_depsgraph_get()
    collections = _render_collections(depsgraph.view_layer)
    flag = "visible_shadow" if purpose == "shadow" else "visible_camera"
    positions = {}   # mesh datablock pointer -> (pos, corners)
    triangles = {}   # mesh datablock pointer -> tri
    parts, skipped = [], {}

    def skip(reason):
        skipped[reason] = skipped.get(reason, 0) + 1

    def mesh_reader(mesh, key):
        def read():
            if key not in triangles:
                triangles[key] = mesh_triangles(mesh)
            return triangles[key]
        return read

    for inst in depsgraph.object_instances:
        ob = inst.object
        if ob.type not in MESH_LIKE:
            continue
        original = ob.original
        if (inst.is_instance and inst.parent is not None and inst.parent.original == original
                and original.type != "MESH"):
            continue  # a curve's or text's own mesh component: to_mesh() below already has it
        reason = _renders(original, collections) if not inst.is_instance else None
        if inst.is_instance:
            parent = inst.parent.original if inst.parent else None
            if parent is not None and parent.hide_render:
                reason = "instanced by an object hidden for render"
        if reason is None and not getattr(ob, flag, True):
            reason = f"{flag} off"
        if reason:
            skip(reason)
            continue
        matrix = np.array(inst.matrix_world, dtype=np.float64)
        if ob.type == "MESH":
            key = ob.data.as_pointer()
            if key not in positions:
                pos = mesh_positions(ob.data)
                positions[key] = (pos, _local_bounds_corners(pos) if len(pos) else None)
            pos, corners = positions[key]
            face_count = len(ob.data.loops) - 2 * len(ob.data.polygons)  # triangles, without making them
            # An instance's mesh may not outlive this iteration: its triangles are read now.
            tri = mesh_reader(ob.data, key)
            if inst.is_instance and face_count:
                tri = tri()
        else:
            key = ("to_mesh", original.as_pointer())
            if key not in positions:
                try:
                    mesh = ob.to_mesh()
                except RuntimeError:
                    mesh = None
                if mesh is None:
                    positions[key] = (np.zeros((0, 3), np.float32), None)
                    triangles[key] = np.zeros((0, 3), np.int32)
                else:
                    pos = mesh_positions(mesh).copy()
                    positions[key] = (pos, _local_bounds_corners(pos) if len(pos) else None)
                    triangles[key] = mesh_triangles(mesh).copy()
                    ob.to_mesh_clear()
            pos, corners = positions[key]
            tri = triangles[key]
            face_count = len(tri)
        if face_count == 0:
            skip("no faces")
            continue
        if purpose == "camera" and camera_params is not None:
            world_corners = corners @ matrix[:3, :3].T + matrix[:3, 3]
            if cam.box_outside_frustum(camera_params, camera_matrix, world_corners):
                skip("outside the camera frustum")
                continue
        world = (pos.astype(np.float64) @ matrix[:3, :3].T + matrix[:3, 3]).astype(np.float32)
        name = original.name if not inst.is_instance else f"{inst.parent.original.name}/{original.name}"
        parts.append([name, inst.is_instance, original.name, world, tri])
    return SceneScan(parts, skipped, time.perf_counter() - start)


def camera_params(scene, camera_object):
    """CameraParams of a camera object under the scene's render settings."""
    if camera_object is None or camera_object.type != "CAMERA":
        raise ValueError("the scene has no active camera")
    c = camera_object.data
    r = scene.render
    return cam.CameraParams(
        type=c.type, lens=c.lens, sensor_width=c.sensor_width, sensor_height=c.sensor_height,
        sensor_fit=c.sensor_fit, shift_x=c.shift_x, shift_y=c.shift_y, ortho_scale=c.ortho_scale,
        clip_start=c.clip_start, clip_end=c.clip_end, resolution_x=r.resolution_x,
        resolution_y=r.resolution_y, resolution_percentage=r.resolution_percentage,
        pixel_aspect_x=r.pixel_aspect_x, pixel_aspect_y=r.pixel_aspect_y)


def receiver_arrays(obj, depsgraph):
    """World positions and normals (float64) of an object's evaluated vertices, which must
    correspond one to one with the original mesh's vertices."""
    ev = obj.evaluated_get(depsgraph)
    mesh = ev.data
    if len(mesh.vertices) != len(obj.data.vertices):
        raise ValueError(f"{obj.name}: modifiers change the vertex count "
                         f"({len(obj.data.vertices)} -> {len(mesh.vertices)}); apply them or disable them first")
    pos = mesh_positions(mesh)  # a receiver's triangles are not needed (the export has them)
    nrm = vertex_normals(mesh).astype(np.float64)
    m = np.array(ev.matrix_world, dtype=np.float64)
    world = pos.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
    normal_matrix = np.linalg.inv(m[:3, :3]).T
    wn = nrm @ normal_matrix.T
    length = np.linalg.norm(wn, axis=1, keepdims=True)
    wn = np.where(length > 0, wn / np.where(length > 0, length, 1), 0.0)
    return world, wn
