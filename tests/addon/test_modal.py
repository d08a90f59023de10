# SPDX-License-Identifier: GPL-3.0-or-later
"""The modal path of the operators (what the panel's buttons run), driven by hand.

Background Blender runs execute() even for INVOKE_DEFAULT and has no event loop, so this test
runs the operator's real start_modal() and modal() (real worker thread, native calls, timer and
scene writes) on a plain object standing in for the operator instance, and feeds it the timer
and Esc events the window manager would send."""
import importlib
import time

import bpy
import numpy as np
import pytest

import addon_scenes as scenes
from addon_env import MODULE


class Event:
    def __init__(self, type, value="NOTHING"):
        self.type, self.value = type, value


class NoneSet:
    def is_property_set(self, name):
        return False


def harness():
    common = importlib.import_module(MODULE + ".addon.operators.common")
    bake = importlib.import_module(MODULE + ".addon.operators.bake")

    class Harness(common.JobOperator):
        bl_label = "Bake Light Visibility"
        properties = NoneSet()
        make_job = bake.SIGHTLINE_OT_bake_light_visibility.make_job

        def __init__(self):
            self.reports = []

        def report(self, kind, message):
            self.reports.append((set(kind), message))

    return Harness()


@pytest.fixture
def scene(empty_scene):
    g = scenes.grid(n=41)
    scenes.box()
    scenes.point_light(radius=0.3)
    scenes.select_only(g)
    return g


def drive(op, context, first=None, timeout=120.0):
    seen = []
    if first is not None:
        assert op.modal(context, first) == {"RUNNING_MODAL"}
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        result = op.modal(context, Event("TIMER"))
        seen.append(context.scene.sightline.progress)
        if result != {"RUNNING_MODAL"}:
            return result, seen
        assert context.scene.sightline.running
        time.sleep(0.02)
    raise AssertionError("the modal job did not end")


def test_modal_bake_runs_on_a_worker_and_writes_at_the_end(scene):
    bpy.context.scene.sightline.samples = 64
    op = harness()
    assert op.start_modal(bpy.context)
    assert bpy.context.scene.sightline.running
    assert "LightVisibility" not in scene.data.color_attributes  # nothing written while running
    result, progress = drive(op, bpy.context)
    assert result == {"FINISHED"}
    assert not bpy.context.scene.sightline.running
    assert all(0.0 <= p <= 1.0 for p in progress)
    values = scenes.color_values(scene, "LightVisibility")[:, 0]
    assert values.min() == 0.0 and values.max() == 1.0
    assert any("INFO" in kind for kind, _ in op.reports)


def test_esc_cancels_and_changes_nothing(scene):
    attr = scene.data.color_attributes.new("LightVisibility", "FLOAT_COLOR", "POINT")
    attr.data.foreach_set("color", np.full(len(scene.data.vertices) * 4, 0.25, np.float32))
    bpy.context.scene.sightline.samples = 4096  # long enough to be cancelled while running
    op = harness()
    assert op.start_modal(bpy.context)
    result, _ = drive(op, bpy.context, first=Event("ESC", "PRESS"))
    assert result == {"CANCELLED"}
    assert any("Cancelled" in message for _, message in op.reports)
    assert not bpy.context.scene.sightline.running
    assert np.all(scenes.color_values(scene, "LightVisibility") == 0.25)


def test_a_cancelled_light_bake_stops_making_its_rays(scene, monkeypatch):
    """Cancelled while a bake traces its first batch, it makes no more than the batches already
    begun: the rays are made in Python, a few batches ahead of the trace, and no native call
    interrupts that."""
    from addon_jobs import light_job
    vis = importlib.import_module(MODULE + ".addon.core.visibility")
    made, traced = [], []
    make, trace = vis.LightPlan.make, vis.occluded_prepared
    monkeypatch.setattr(vis.LightPlan, "make", lambda self, job: made.append(1) or make(self, job))
    monkeypatch.setattr(vis, "MAX_RAYS_PER_BATCH", 1 << 12)  # 64 receivers a batch: 27 batches a light
    job = light_job(samples=64)

    def esc_while_tracing(*args, **kwargs):
        traced.append(1)
        job.tracker.cancel()
        return trace(*args, **kwargs)

    monkeypatch.setattr(vis, "occluded_prepared", esc_while_tracing)
    job.run_compute()
    assert job.cancelled and job.error is None and job.values is None
    assert traced == [1]  # that batch's native call stopped, and the trace with it
    assert 0 < len(made) <= 1 + vis.PLAN_THREADS + 1  # it, and those begun ahead of it


def test_a_cancelled_bake_cancels_its_trees_build(scene, monkeypatch):
    """The tree's build has a Progress of its own (Tracker.build_progress), cancelled with the
    job's: a cancelled job does not go on to trace."""
    from addon_jobs import light_job
    vis = importlib.import_module(MODULE + ".addon.core.visibility")
    monkeypatch.setattr(vis, "trace_light_plan", lambda *args, **kwargs: pytest.fail("traced after the cancel"))
    job = light_job(samples=4)
    job.tracker.cancel()
    job.run_compute()
    assert job.cancelled and job.error is None and job.values is None
