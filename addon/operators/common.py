# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared operator machinery: one job = prepare (main thread, reads bpy), compute (worker
thread, numpy and native calls only), apply (main thread, writes bpy data).

execute() runs the three in a row for scripts. invoke() runs compute on a worker thread
and polls it from a modal timer, drawing progress in the panel; Esc cancels. A job that is
cancelled or fails never reaches apply, so it changes nothing.
"""
import threading

import bpy

from .. import engine
from ..core.visibility import Tracker


class UserError(Exception):
    """A problem with the scene or the options, reported to the user as is."""


class Job:
    def __init__(self, total_rays):
        kd = engine.kd()
        self.tracker = Tracker(kd.Progress(), total_rays, build_progress=kd.Progress())
        self.error = None
        self.cancelled = False

    def stop_if_cancelled(self):
        """Raises Cancelled once the user has cancelled: for compute()'s own Python loops,
        which no native call interrupts."""
        if self.tracker.cancelled:
            raise engine.kd().Cancelled("cancelled")

    def compute(self):  # worker thread: no bpy
        raise NotImplementedError

    def apply(self, context, operator):  # main thread
        raise NotImplementedError

    def run_compute(self):
        """compute() with every failure captured, so the worker thread never dies silently."""
        kd = engine.kd()
        try:
            self.compute()
        except kd.Cancelled:
            self.cancelled = True
        except Exception as ex:  # reported by the operator
            self.error = ex


def settings(context):
    return context.scene.sightline


def option(operator, context, name, setting=None):
    """The operator's own property when the caller set it, else the scene setting."""
    if operator.properties.is_property_set(name):
        return getattr(operator, name)
    return getattr(settings(context), setting or name)


def ray_options(operator, context):
    """(query, tree options) from the operator's properties or the scene's settings: the
    traversal the rays take, and the tree's edge test (engine.build_tree's exact_edges)."""
    return ({"algorithm": engine.ALGORITHMS[option(operator, context, "algorithm")]},
            {"exact_edges": bool(option(operator, context, "exact_edges"))})


def not_running(cls, context):
    if context.scene is None:
        cls.poll_message_set("No scene")
        return False
    if settings(context).running:
        cls.poll_message_set("A Sightline job is running (Esc cancels it)")
        return False
    if context.mode != "OBJECT":
        cls.poll_message_set("Switch to Object Mode first")
        return False
    return True


def has_selected_mesh(cls, context):
    """A bake's poll: something to bake into."""
    if not any(ob.type == "MESH" for ob in context.selected_objects):
        cls.poll_message_set("Select one or more mesh objects to bake")
        return False
    return True


def not_running_with_camera(cls, context):
    """not_running, and the scene has an active camera (the camera operators' poll)."""
    if not not_running(cls, context):
        return False
    if context.scene.camera is None:
        cls.poll_message_set("The scene has no active camera")
        return False
    return True


def redraw_panels(context):
    wm = context.window_manager
    for window in wm.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


class JobOperator:
    """Mixin for bpy.types.Operator subclasses that define make_job(context)."""

    _timer = None
    _thread = None
    _job = None

    def make_job(self, context):
        raise NotImplementedError

    def _prepare(self, context):
        try:
            return self.make_job(context)
        except (UserError, ValueError, TypeError, OSError) as ex:
            self.report({"ERROR"}, str(ex))
            return None

    def _finish(self, context, job):
        kd = engine.kd()
        if job.cancelled:
            self.report({"WARNING"}, "Cancelled: nothing was changed")
            return {"CANCELLED"}
        if job.error is not None:
            if isinstance(job.error, kd.Cancelled):
                self.report({"WARNING"}, "Cancelled: nothing was changed")
            else:
                self.report({"ERROR"}, f"{type(job.error).__name__}: {job.error}; nothing was changed")
            return {"CANCELLED"}
        try:
            job.apply(context, self)
        except (UserError, ValueError, RuntimeError) as ex:
            self.report({"ERROR"}, str(ex))
            return {"CANCELLED"}
        return {"FINISHED"}

    def execute(self, context):
        job = self._prepare(context)
        if job is None:
            return {"CANCELLED"}
        job.run_compute()
        return self._finish(context, job)

    def invoke(self, context, event):
        if not self.start_modal(context):
            return {"CANCELLED"}
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def start_modal(self, context):
        """Prepare, start the worker thread and the polling timer; False when refused."""
        job = self._prepare(context)
        if job is None:
            return False
        s = settings(context)
        s.running, s.progress, s.status = True, 0.0, self.bl_label
        self._job = job
        self._thread = threading.Thread(target=job.run_compute, name="sightline-job", daemon=True)
        self._thread.start()
        self._timer = context.window_manager.event_timer_add(0.1, window=context.window)
        return True

    def modal(self, context, event):
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            job.tracker.cancel()
            settings(context).status = "Cancelling..."
            return {"RUNNING_MODAL"}  # Esc is ours while a job runs
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        s = settings(context)
        s.progress = job.tracker.fraction()
        s.status = "Cancelling..." if job.tracker.cancelled else self.bl_label
        redraw_panels(context)
        if self._thread.is_alive():
            return {"RUNNING_MODAL"}
        context.window_manager.event_timer_remove(self._timer)
        s.running, s.progress, s.status = False, 0.0, ""
        redraw_panels(context)
        return self._finish(context, job)

    def cancel(self, context):  # Blender closes the window or file while running
        if self._job is not None:
            self._job.tracker.cancel()
            self._thread.join()
        if self._timer is not None:
            context.window_manager.event_timer_remove(self._timer)
        settings(context).running = False


def record_summary(context, operation, rays, mrays, seconds, summary, disagreement=-1.0,
                   embreex_mrays=0.0, attribute=""):
    s = settings(context)
    s.last_operation = operation
    s.last_rays = int(min(rays, 2**31 - 1))
    s.last_mrays_per_s = mrays
    s.last_seconds = seconds
    s.last_disagreement = disagreement
    s.last_embreex_mrays_per_s = embreex_mrays
    s.last_summary = summary
    if attribute:
        s.last_attribute = attribute
