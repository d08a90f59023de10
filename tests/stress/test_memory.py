# SPDX-License-Identifier: GPL-3.0-or-later
"""Running out of memory gives MemoryError, never a crash (a crash inside Blender loses the
user's unsaved work). Each test runs memory_child.py under an address-space limit (`ulimit -v`)
and reads its report."""
import os
import signal
import subprocess
import sys

import pytest

from stress_scenes import SANITIZED

CHILD = os.path.join(os.path.dirname(os.path.abspath(__file__)), "memory_child.py")

pytestmark = pytest.mark.skipif(SANITIZED, reason="ASan reserves terabytes of address space: no ulimit -v under it")


def run_child(*args):
    proc = subprocess.run([sys.executable, CHILD, *args], capture_output=True, text=True, timeout=300)
    lines = proc.stdout.splitlines()
    outcomes = [line.split(" ", 1) for line in lines if line and line[0].isdigit()]
    return proc, outcomes, lines


def describe(proc):
    if proc.returncode < 0:
        return f"child killed by {signal.Signals(-proc.returncode).name}; stderr: {proc.stderr.strip()[-400:]}"
    return f"child exit {proc.returncode}; stderr: {proc.stderr.strip()[-400:]}"


def test_a_big_build_under_ulimit_raises_memory_error_and_the_process_recovers():
    proc, outcomes, lines = run_child("big")
    assert proc.returncode == 0, describe(proc)
    assert [o for _, o in outcomes] == ["MemoryError", "MemoryError"]  # threads=1, then all cores
    assert lines[-1].startswith("recovered")


@pytest.fixture(scope="module")
def sweep():
    # 0 to 40 MiB of headroom in 1 MiB steps: covers running out while copying the input,
    # sorting events, starting build and query threads, and growing the node arrays.
    return run_child("sweep", "40", "1")


def test_memory_limit_sweep_never_crashes(sweep):
    # Found by this sweep (fixed in 0cac392): with about 9 MiB of headroom, build_tree started
    # the first event-sorting std::thread, the second one failed with std::system_error, and
    # the exception unwound past the first, still joinable, thread: std::terminate, SIGABRT.
    proc, outcomes, lines = sweep
    assert proc.returncode == 0, describe(proc) + f"; last attempts: {lines[-3:]}"
    assert lines[-1].startswith("recovered")


def test_memory_limit_failures_are_memory_errors(sweep):
    # Found by this sweep (fixed in 0cac392): when no thread could be started (std::system_error,
    # EAGAIN) the build failed with SL_ERROR_INTERNAL, a RuntimeError, instead of MemoryError or
    # building on the calling thread.
    proc, outcomes, _ = sweep
    assert outcomes, describe(proc)
    wrong = [f"{mib} MiB: {outcome}" for mib, outcome in outcomes if outcome not in ("ok", "MemoryError")]
    assert wrong == []
    assert any(outcome == "ok" for _, outcome in outcomes), "the sweep never reached a working limit"
