# SPDX-License-Identifier: GPL-3.0-or-later
"""Where each speed target stands in one run: a table of (target, measured, met), made from
the same rows as report.py's tables, so that the standing is computed, not written by hand.

The targets (issue 4): TA_B on one thread at least 1.0x embreex on every scene and ray set and
at least 0.5x Embree's C API per thread; at least 1.5x TA_A; 2 threads at least 1.8x one; a
one-core build of at most 2 s per million triangles; at most 40 bytes per triangle; the light
bake at least 50x Cycles'. A target left out of the run (a quick run without the bake, one
core) is left out of the table."""
from . import report

SPD = ("balls", "gears", "mount", "rings", "teapot", "tetra", "tree")
KIND_NAMES = dict(camera="camera", shadow_point="point-light shadows", shadow_area="area-light shadows",
                  random="random")


def _per_set(table):
    """The per-set values of a ratio_table (its geomean column left out)."""
    return [v for r in table for v in r[1:1 + len(report.RAYSETS)] if v is not None]


def _span(values):
    return f"{min(values):.2f} to {max(values):.2f}"


def _by_kind(table):
    """The geomean over the scenes of each ray kind, as 'camera 0.71, point-light shadows 0.51, ...'."""
    parts = []
    for c, kind in enumerate(report.RAYSETS):
        g = report._geomean([r[1 + c] for r in table])
        if g is not None:
            parts.append(f"{KIND_NAMES[kind]} {g:.2f}")
    return ", ".join(parts)


def _count(values, at_least):
    return sum(v >= at_least for v in values)


def _scenes_by_kind(table, at_least):
    """How many scenes reach `at_least`, per ray kind."""
    return ", ".join(f"{KIND_NAMES[kind]} on {sum(r[1 + c] is not None and r[1 + c] >= at_least for r in table)}"
                     for c, kind in enumerate(report.RAYSETS))


def _met(reached, total):
    return f"{'yes' if reached == total else 'no'}: {reached} of {total}"


def _ray_speed(rows):
    out = []
    vs_embreex = report.ratio_table(rows, "sightline TAB", 1, "embreex", 1)
    if vs_embreex:
        v = _per_set(vs_embreex)
        out.append(["TA_B, 1 thread, >= 1.0x embreex on every scene and ray set",
                    f"per set {_span(v)}; geomean over the scenes: {_by_kind(vs_embreex)}",
                    _met(_count(v, 1.0), len(v)) + " sets"])
    vs_c_api = report.ratio_table(rows, "sightline TAB", 1, "Embree C API", 1)
    if vs_c_api:
        v = _per_set(vs_c_api)
        out.append(["TA_B >= 0.5x Embree's C API per thread",
                    f"per set {_span(v)}; geomean over the scenes: {_by_kind(vs_c_api)}",
                    _met(_count(v, 0.5), len(v)) + f" sets; scenes by ray kind: {_scenes_by_kind(vs_c_api, 0.5)} "
                    f"of {len(vs_c_api)}"])
    packets = report.ratio_table(rows, "sightline TAB", 1, "sightline TAA", 1, only=SPD)
    single = report.ratio_table(rows, "sightline TABSINGLE", 1, "sightline TAA", 1, only=SPD)
    if packets and single:
        p, s = _per_set(packets), _per_set(single)
        out.append(["TA_B >= 1.5x TA_A (SPD scenes; the seed reports " + report.SEED_TAB_TAA + ")",
                    f"one ray at a time, as in the seed, {_span(s)} (geomean {report._geomean(s):.2f}); "
                    f"with packets {_span(p)} (geomean {report._geomean(p):.2f})",
                    f"{_met(_count(s, 1.5), len(s))} sets one ray at a time; {_count(p, 1.5)} of {len(p)} "
                    f"with packets"])
    return out


def _threads(rows, cores):
    scaling = report.ratio_table(rows, "sightline TAB", cores, "sightline TAB", 1)
    if cores < 2 or not scaling:
        return []
    target = 1.8 if cores == 2 else 0.9 * cores  # the 1.8x for two; its 90 % on a larger machine
    by_scene = [r[-1] for r in scaling]
    measured = f"per set {_span(_per_set(scaling))}, by scene (geomean) {_span(by_scene)}"
    ceiling = report.ratio_table(rows, report.INDEPENDENT, cores, "sightline TAB", 1)
    if ceiling:
        roof = [r[-1] for r in ceiling]
        share = report._geomean([r[-1] for r in report.ratio_table(rows, "sightline TAB", cores, report.INDEPENDENT,
                                                                    cores)])
        measured += (f"; the machine's own ceiling ({cores} independent one-thread calls at once) "
                     f"{_span(roof)} by scene, at {target} or more on {_count(roof, target)}; TA_B's threads "
                     f"reach {share:.2f} of it (geomean)")
    return [[f"{cores} threads >= {target}x one", measured, _met(_count(by_scene, target), len(by_scene)) + " scenes"]]


def _build(rows):
    table = report.build_table(rows)
    one_core = [(r[5], r[0]) for r in table if r[5] is not None]
    if not one_core:
        return []
    over = ", ".join(f"{name} {s:.2f}" for s, name in sorted(one_core, reverse=True) if s > 2.0)
    low, high = min(one_core), max(one_core)
    measured = f"one core {low[0]:.2f} ({low[1]}) to {high[0]:.2f} ({high[1]}) s per million triangles"
    if over:
        measured += f"; above 2: {over}"
    shuffled = [r[6] for r in table if r[6] is not None]
    if shuffled:
        measured += f"; the same triangles shuffled {_span(shuffled)}"
    measured += f"; on all cores (wall clock) {_span([r[3] for r in table])}"
    reached = sum(s <= 2.0 for s, _ in one_core)
    return [["build <= 2 s per million triangles on one core, and a parallel build", measured,
             _met(reached, len(one_core)) + " scenes"]]


def _bytes(rows):
    full = [r[8] for r in report.build_table(rows) if r[8] is not None]
    if not full:
        return []
    measured = f"full trees {_span(full)}"
    lean = [r[4] for r in report.lean_table(rows) if r[4] is not None]
    if lean:
        measured += f"; trees for the set's rays (`expected_rays`) {_span(lean)}"
    return [["<= 40 bytes per triangle, the whole tree", measured, _met(sum(b <= 40.0 for b in full), len(full))
             + " scenes (full trees)"]]


def _bake(bake):
    if not bake or not bake.get("cycles_s"):
        return []
    cycles = bake["cycles_s"]
    speedups = []
    if bake.get("operator") and bake.get("operator_1_s"):
        speedups.append(("the operator, 1 sample", cycles / bake["operator_1_s"]))
    if bake.get("library_s"):
        speedups.append(("the library path", cycles / bake["library_s"]))
    if not speedups:
        return []
    measured = "; ".join(f"{name} {x:.0f}x" for name, x in speedups) + f" (Cycles {cycles:.1f} s)"
    reached = sum(x >= 50.0 for _, x in speedups)
    return [["light-visibility bake >= 50x Cycles' SHADOW bake, end to end", measured,
             _met(reached, len(speedups)) + " paths"]]


def targets_table(rows, cores, bake=None):
    """[target, measured, met] for every target this run measured."""
    return _ray_speed(rows) + _threads(rows, cores) + _build(rows) + _bytes(rows) + _bake(bake)


def targets_section(rows, cores, bake=None):
    table = targets_table(rows, cores, bake)
    if not table:
        return []
    return ["## Targets", "",
            "Each target's standing in this run, from the tables below: the ratios of one run, engines "
            "interleaved on the same rays, so they hold though the seconds drift; between runs they move by "
            "about 10 %.", "",
            report._table(["target", "measured", "met"], table), ""]
