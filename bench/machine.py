# SPDX-License-Identifier: GPL-3.0-or-later
"""What the numbers came from: CPU model, cores, load, versions."""
import os
import platform
import statistics
import time


def load():
    try:
        return os.getloadavg()
    except OSError:
        return (float("nan"),) * 3


def cpu_ticks():
    """(steal, total) of /proc/stat's cpu line, in clock ticks since boot; None off Linux.
    Steal is time the hypervisor gave this VM's virtual CPUs to other guests: on a shared host it
    takes the second core from a two-thread run, and here thread CPU time rose with it too (a run
    with 10 % steal built every tree at about half its usual speed), so every engine slows."""
    try:
        with open("/proc/stat") as f:
            fields = f.readline().split()
    except OSError:
        return None
    if not fields or fields[0] != "cpu" or len(fields) < 9:
        return None
    ticks = [int(x) for x in fields[1:9]]  # user nice system idle iowait irq softirq steal
    return ticks[7], sum(ticks)


def steal_share(start, end):
    """The fraction of the machine's CPU time stolen between two cpu_ticks() readings."""
    if not start or not end or end[1] <= start[1]:
        return None
    return (end[0] - start[0]) / (end[1] - start[1])


HOST_REFERENCE_ROUNDS = 5


def host_reference_seconds(rounds=HOST_REFERENCE_ROUNDS):
    """Thread-CPU seconds of a fixed workload that no change to this project touches: numpy's
    sort of the same 2M float32 values (8 MB, branchy and bound by memory, as the tree's build
    is), the median of `rounds`. The shared host's speed drifts between runs with nothing to
    show for it in the load or the steal time: room-97k's one-core build, its code unchanged,
    took 3.35 s per million triangles in the run at 8223cdc and 2.03 in the one at 37e83b7. Read
    beside a run's seconds, this says how fast the host was then."""
    import numpy as np
    values = np.random.default_rng(0).random(1 << 21, dtype=np.float32)
    times = []
    for _ in range(rounds):
        work = values.copy()
        start = time.thread_time()
        work.sort()
        times.append(time.thread_time() - start)
    return statistics.median(times)


def reference_note(start, end, rounds=HOST_REFERENCE_ROUNDS):
    """The run's host_reference_seconds (median of `rounds`) at its start and end, as latest.md
    says them."""
    if start is None or end is None:
        return ""
    return (f" Host reference (numpy's sort of 2M float32, thread CPU, median of {rounds}): {1e3 * start:.0f} ms at the "
            f"start, {1e3 * end:.0f} ms at the end; the host's speed drifts between runs, so compare it before "
            f"comparing two runs' seconds.")


def _cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _versions():
    out = {"python": platform.python_version()}
    try:
        import numpy
        out["numpy"] = numpy.__version__
    except ImportError:
        pass
    try:
        from importlib.metadata import version
        out["embreex"] = version("embreex")
    except Exception:
        pass
    try:
        import sightline_kd
        out["sightline_kd"] = sightline_kd.version()
        out["packet lanes"] = sightline_kd.packet_lanes()
    except Exception:
        out["sightline_kd"] = "not built"
    return out


def _commit():
    import subprocess
    try:
        root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        return subprocess.run(["git", "-C", root, "log", "-1", "--format=%h"], capture_output=True, text=True,
                              timeout=10).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def describe():
    return dict(cpu=_cpu_model(), cores=os.cpu_count(), load_start=load(), ticks_start=cpu_ticks(),
                kernel=platform.release(),
                date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), versions=_versions(), commit=_commit())


def summary(info):
    la = info["load_start"]
    v = ", ".join(f"{k} {val}" for k, val in info["versions"].items())
    return (f"machine: {info['cpu']}, {info['cores']} cores, load {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}, "
            f"Linux {info['kernel']}, {info['date']}, commit {info.get('commit', '?')}; {v}")
