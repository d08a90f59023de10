# SPDX-License-Identifier: GPL-3.0-or-later
"""latest.csv (every row), latest.md (summaries, then every row) and speed_vs_error.png."""
import csv
import json
import math
import os
import sys
from collections import defaultdict

from .machine import reference_note, summary

RAYSETS = ("camera", "shadow_point", "shadow_area", "random")
SEED_TAB_TAA = "1.54 to 2.10"
COLUMNS = ["scene", "family", "triangles", "rays", "n_rays", "engine", "threads", "settings", "mrays", "vs_embreex",
           "mrays_cpu", "vs_embreex_cpu", "process_cpu_s",
           "build_s", "build_cpu_s", "build_1core_s", "build_1core_shuffled_s", "bytes", "bytes_per_tri", "oracle_rays", "ambiguous", "disagree", "false_hits", "leaks",
           "t_err_p99", "t_err_max", "note"]


def _f(x, digits=2):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if isinstance(x, float):
        if x != 0 and (abs(x) < 10 ** -digits or abs(x) >= 1e5):
            return f"{x:.1e}"
        return f"{x:.{digits}f}"
    return str(x)


def _table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(_f(c) if not isinstance(c, str) else c for c in r) + " |" for r in rows]
    return "\n".join(out)


def _geomean(xs):
    xs = [x for x in xs if x and x > 0]
    return math.exp(sum(map(math.log, xs)) / len(xs)) if xs else None


def _main_rows(rows):
    return [r for r in rows if not r.get("sweep")]


def _index(rows):
    """(scene, rays, engine, threads) -> row, for the default settings."""
    return {(r["scene"], r["rays"], r["engine"], r["threads"]): r for r in _main_rows(rows)}


def _scenes(rows):
    seen = []
    for r in _main_rows(rows):
        if r["scene"] not in seen:
            seen.append(r["scene"])
    return seen


def ratio_table(rows, engine, threads, against, against_threads, title_cols=RAYSETS, only=None):
    """Speed ratios; 1-thread against 1-thread uses thread-CPU time (see run.timed)."""
    idx = _index(rows)
    key = "mrays_cpu" if threads == 1 and against_threads == 1 else "mrays"
    out = []
    for s in _scenes(rows):
        if only and not any(s.startswith(o + "-") for o in only):
            continue
        vals = []
        for rs in title_cols:
            a, b = idx.get((s, rs, engine, threads)), idx.get((s, rs, against, against_threads))
            vals.append(a[key] / b[key] if a and b and a.get(key) and b.get(key) else None)
        if any(v is not None for v in vals):
            out.append([s] + vals + [_geomean(vals)])
    return out


SORTED_EMBREEX = "embreex, Sightline's order"


def order_table(rows):
    """Per scene, on the sets sightline_kd reorders (camera rays by tiles, shadow rays sorted):
    embreex on Sightline's order against embreex on the set's own order, and TA_B against
    embreex on Sightline's order (thread-CPU time)."""
    sets = ("camera", "shadow_point", "shadow_area")
    gain = {r[0]: r[1:4] for r in ratio_table(rows, SORTED_EMBREEX, 1, "embreex", 1, title_cols=sets)}
    ours = {r[0]: r[1:4] for r in ratio_table(rows, "sightline TAB", 1, SORTED_EMBREEX, 1, title_cols=sets)}
    return [[s, *gain[s], *ours.get(s, [None] * 3)] for s in _scenes(rows) if s in gain]


def work_efficiency(rows, engine, threads):
    idx = _index(rows)
    out = []
    for s in _scenes(rows):
        vals = []
        for rs in RAYSETS:
            one, many = idx.get((s, rs, engine, 1)), idx.get((s, rs, engine, threads))
            ok = one and many and one.get("process_cpu_s") and many.get("process_cpu_s")
            vals.append(one["process_cpu_s"] / many["process_cpu_s"] if ok else None)
        if any(v is not None for v in vals):
            out.append([s] + vals + [_geomean(vals)])
    return out


def speed_table(rows, engine, threads, key="mrays"):
    idx = _index(rows)
    out = []
    for s in _scenes(rows):
        vals = [idx.get((s, rs, engine, threads), {}).get(key) for rs in RAYSETS]
        if any(v is not None for v in vals):
            out.append([s] + vals)
    return out


LEAN = "sightline TAB, tree for its rays"  # built with expected_rays = the rays per set
# Independent one-thread calls at once, one per core (engines.SightlineIndependent): the
# machine's ceiling for threads. Its answers are TA_B's, so the error table and plot leave it out.
INDEPENDENT = "sightline TAB, independent 1-thread calls"


# TA_B on a tree built with precise_t=False: t from the triangle's plane in float.
FAST_T = "sightline TAB, float32 t"
# TA_B on a tree built with exact_edges=True: hit or miss as exact arithmetic says.
EXACT_EDGES = "sightline TAB, exact edges"


def precision_table(rows, variant=FAST_T):
    """A variant of the triangle test (FAST_T, EXACT_EDGES) against the default, both TA_B on
    one thread: its speed over the default's per ray set (thread-CPU), and each one's errors,
    the worst over the four sets (t error) and their sum (disagree + leaks)."""
    idx = _index(rows)
    out = []
    for s in _scenes(rows):
        precise = [idx.get((s, rs, "sightline TAB", 1)) for rs in RAYSETS]
        fast = [idx.get((s, rs, variant, 1)) for rs in RAYSETS]
        if not all(precise) or not all(fast):
            continue
        ratios = [f["mrays_cpu"] / p["mrays_cpu"] if p.get("mrays_cpu") and f.get("mrays_cpu") else None
                  for p, f in zip(precise, fast)]

        def worst(rs_rows, key):
            vals = [r.get(key) for r in rs_rows if r.get(key) is not None and not math.isnan(r.get(key))]
            return max(vals) if vals else None

        def wrong(rs_rows):
            return sum(int(r.get("disagree") or 0) + int(r.get("leaks") or 0) for r in rs_rows)

        out.append([s, *ratios, _geomean(ratios), worst(precise, "t_err_p99"), worst(fast, "t_err_p99"),
                    worst(precise, "t_err_max"), worst(fast, "t_err_max"), wrong(precise), wrong(fast)])
    return out


def lean_table(rows):
    """The tree built for the rays it traces against the full tree and embreex: build, bytes,
    speed, and end to end: the build plus one set of rays (the count the tree was built for),
    averaged over the four sets (wall clock)."""
    idx = _index(rows)
    out = []
    for s in _scenes(rows):
        full = [idx.get((s, rs, "sightline TAB", 1)) for rs in RAYSETS]
        lean = [idx.get((s, rs, LEAN, 1)) for rs in RAYSETS]
        emb = [idx.get((s, rs, "embreex", 1)) for rs in RAYSETS]
        if not all(full) or not all(lean):
            continue
        ratios = [b["mrays_cpu"] / a["mrays_cpu"] if a.get("mrays_cpu") and b.get("mrays_cpu") else None
                  for a, b in zip(full, lean)]

        def total(rs_rows):
            if not all(rs_rows) or any(r.get("build_s") is None for r in rs_rows):
                return None
            return rs_rows[0]["build_s"] + sum(r["n_rays"] / (r["mrays"] * 1e6) for r in rs_rows) / len(rs_rows)
        f0, l0 = full[0], lean[0]
        out.append([s, f0["build_s"], l0["build_s"], f0["bytes_per_tri"], l0["bytes_per_tri"], _geomean(ratios),
                    total(full), total(lean), total(emb) if all(emb) else None])
    return out


def build_table(rows):
    out, done = [], set()
    for r in _main_rows(rows):
        if r["engine"].startswith("sightline") and r["threads"] == 1 and r["scene"] not in done and r["bytes"]:
            done.add(r["scene"])
            cpu, one = r.get("build_cpu_s"), r.get("build_1core_s")
            mixed = r.get("build_1core_shuffled_s")
            out.append([r["scene"], r["triangles"], r["build_s"], r["build_s"] / r["triangles"] * 1e6,
                        cpu / r["triangles"] * 1e6 if cpu else None,
                        one / r["triangles"] * 1e6 if one else None,
                        mixed / r["triangles"] * 1e6 if mixed else None,
                        one / mixed if one and mixed else None, r["bytes_per_tri"]])
    return out


def error_table(rows):
    agg = defaultdict(lambda: dict(rays=0, oracle=0, amb=0, dis=0, fh=0, lk=0, p99=None, mx=None))
    for r in _main_rows(rows):
        if r["engine"] == INDEPENDENT:
            continue
        a = agg[(r["engine"], r["threads"])]
        a["rays"] += r["n_rays"]
        a["oracle"] += r.get("oracle_rays") or 0
        a["amb"] += r.get("ambiguous") or 0
        a["dis"] += r.get("disagree") or 0
        a["fh"] += r.get("false_hits") or 0
        a["lk"] += r.get("leaks") or 0
        for k, key in (("p99", "t_err_p99"), ("mx", "t_err_max")):
            v = r.get(key)
            if v is not None and not math.isnan(v):  # none on occlusion-only engines: "-"
                a[k] = v if a[k] is None else max(a[k], v)
    return [[e, t, a["rays"], a["oracle"], a["amb"], a["dis"], a["fh"], a["lk"], a["p99"], a["mx"]]
            for (e, t), a in agg.items()]


def write(folder, rows, offset_rows, info, bake=None):
    os.makedirs(folder, exist_ok=True)
    paths = []
    # everything the markdown is made from, so `python -m bench.report` can redo it
    with open(os.path.join(folder, "latest.json"), "w") as f:
        json.dump(dict(rows=rows, offset_rows=offset_rows, info=info, bake=bake), f, default=float)
    csv_path = os.path.join(folder, "latest.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS + ["sweep"], extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    paths.append(csv_path)
    png = plot(os.path.join(folder, "speed_vs_error.png"), rows)
    if png:
        paths.append(png)
    md_path = os.path.join(folder, "latest.md")
    with open(md_path, "w") as f:
        f.write(markdown(rows, offset_rows, info, png, bake))
    paths.append(md_path)
    return paths


def bake_section(bake):
    L = ["## End to end: light visibility into a color attribute (100k-vertex grid, one point light)", ""]
    if bake is None:
        return L + ["Not run (quick mode or --no-bake).", ""]
    rows = [["Cycles SHADOW bake (1 sample, CPU)", bake["cycles_s"], 1.0],
            ["sightline_kd library path (export, build, occluded, write)", bake["library_s"],
             bake["cycles_s"] / bake["library_s"]]]
    if bake.get("operator"):
        for samples in (1, 16):
            key = f"operator_{samples}_s"
            if key in bake:
                rows.append([f"bpy.ops.sightline.bake_light_visibility, {samples} sample{'s' if samples > 1 else ''}",
                             bake[key], bake["cycles_s"] / bake[key]])
    L += [_table(["path", "seconds", "x Cycles (target >= 50)"], rows), ""]
    if not bake.get("operator"):
        L += ["The add-on's `sightline.bake_light_visibility` was not available (no extension zip in dist/: "
              "`make extension`); the library row is the same work without the add-on.", ""]
    else:
        L += ["Vertices where the operator (1 sample) and the library path disagree: "
              f"{bake.get('operator_1_disagree_library')}; with 16 samples: {bake.get('operator_16_disagree_library')}.", ""]
    L += [f"{bake['vertices']} vertices; the library path finds {bake['library_lit']} lit. Vertices where Cycles' "
          f"shadow value (thresholded at 0.5) and ours disagree: {bake['disagree']}. `python -m bench.bake_check` "
          "shows they are Cycles': ours matches mathutils' BVHTree.ray_cast on every vertex, while Cycles' SHADOW "
          "bake reads about 0.5 in full shadow and mixes each corner with the one half a row away in loop order "
          "(bench/README.md).", ""]
    return L


def steal_note(steal):
    """The run's steal time (bench/machine.py), where the platform reports it."""
    if steal is None:
        return ""
    return (f" Steal time (the hypervisor running other guests on this VM's cores) was {100 * steal:.0f} % of the "
            f"machine's CPU time during the run" + (": every speed is lower and the two-thread figures mean "
                                                   "little." if steal >= 0.05 else "."))


def markdown(rows, offset_rows, info, png, bake=None):
    cores = info["cores"]
    L = [f"# Sightline benchmark ({info['mode']} run)", "",
         f"{summary(info)}. Load at the end: " + " ".join(f"{x:.2f}" for x in info["load_end"]) +
         f". Took {info['seconds']:.0f} s."
         + reference_note(info.get("reference_start"), info.get("reference_end")) + steal_note(info.get("steal")), "",
         "Speeds are medians of the timed runs after one warm-up, all engines on the same rays in one run, "
         "interleaved run by run. Single-thread speeds and ratios use the calling thread's CPU time "
         "(other jobs share this 2-core machine and take wall time by the second); thread scaling uses "
         "wall time, so it is only meaningful when the load figures above are low. "
         "Error is against a float64 oracle (brute force over every triangle, with an error bound per test; "
         "`ambiguous` rays lie within that bound of an edge or of tmin/tmax and are not scored). "
         "`false hits`: a hit the oracle rules out, or a claimed triangle that float64 says is missed by "
         "more than float32 rounding; `leaks`: a miss where a hit is certain, or a hit behind a surface "
         "that some engine's claim shows is nearer (verified in float64, and in exact arithmetic where "
         "the engines differ). t error is relative, against float64 "
         "recomputed on the claimed triangle.", ""]
    from .targets import targets_section  # here: targets.py builds on this module's tables
    L += targets_section(rows, cores, bake)
    if png:
        L += [f"![speed against error]({os.path.basename(png)})", ""]
    have_sl = any(r["engine"].startswith("sightline") for r in rows)
    if have_sl:
        L += ["## TA_B against embreex (1 thread; target >= 1.0)", "",
              _table(["scene", *RAYSETS, "geomean"], ratio_table(rows, "sightline TAB", 1, "embreex", 1)), ""]
        order = order_table(rows)
        if order:
            L += ["## Ray order (1 thread)", "",
                  "sightline_kd traces camera rays in row order by 8x8 tiles and sorts scattered shadow rays "
                  "(by direction class, then the origin's Morton code: native/src/ray_order.cpp), timed as "
                  "part of its call; the table above gives embreex the set's own order, as a caller would. "
                  "Here embreex also gets Sightline's order, arranged outside its timing: what the order "
                  "alone is worth to it, and TA_B against it on equal terms.", "",
                  _table(["scene", "embreex reordered / given, camera", "point", "area",
                          "TA_B / embreex reordered, camera", "point", "area"], order), ""]
        L += ["## TA_B against Embree's C API per thread (target >= 0.5)", "",
              _table(["scene", *RAYSETS, "geomean"], ratio_table(rows, "sightline TAB", 1, "Embree C API", 1)), ""]
        tab_taa = ratio_table(rows, "sightline TAB", 1, "sightline TAA", 1,
                              only=("balls", "gears", "mount", "rings", "teapot", "tetra", "tree"))
        L += [f"## TA_B / TA_A per SPD scene (1 thread; the seed reports {SEED_TAB_TAA}; target >= 1.5)", "",
              _table(["scene", *RAYSETS, "geomean", "seed (Havran)"], [r + [SEED_TAB_TAA] for r in tab_taa]), ""]
        single_taa = ratio_table(rows, "sightline TABSINGLE", 1, "sightline TAA", 1,
                                 only=("balls", "gears", "mount", "rings", "teapot", "tetra", "tree"))
        L += ["## TA_B one ray at a time / TA_A per SPD scene (1 thread; both single rays, as in the seed)", "",
              _table(["scene", *RAYSETS, "geomean", "seed (Havran)"], [r + [SEED_TAB_TAA] for r in single_taa]), ""]
        L += ["## Packets: TA_B / TA_B one ray at a time (1 thread; the same answers bit for bit)", "",
              "Groups of four consecutive rays walk the tree as one packet when their directions share signs "
              "and dominant axis and their origins lie within 1/8 of the scene's extent (camera rays); "
              "the others go one at a time (these shadow rays start at random surface points; random rays).", "",
              _table(["scene", *RAYSETS, "geomean"], ratio_table(rows, "sightline TAB", 1, "sightline TABSINGLE", 1)), ""]
        if cores > 1:
            L += [f"## Threads: TA_B {cores} threads / 1 thread (target >= 1.8)", "",
                  _table(["scene", *RAYSETS, "geomean"], ratio_table(rows, "sightline TAB", cores, "sightline TAB", 1)), ""]
            ceiling = ratio_table(rows, INDEPENDENT, cores, "sightline TAB", 1)
            if ceiling:
                L += [f"## Threads: the machine's ceiling, {cores} independent 1-thread TA_B calls at once / one alone", "",
                      f"{cores} calls on the same tree and rays, each on one thread, started together "
                      "(wall clock, their rays in all): they share nothing but the tree, so what they lose "
                      "against one call alone is the machine's (shared caches, memory and clock; on a virtual "
                      "machine the host's other guests), and no threading can do better (their wrapper's "
                      "checks, a few microseconds a call, take turns under Python's GIL).", "",
                      _table(["scene", *RAYSETS, "geomean"], ceiling), "",
                      f"## Threads: TA_B {cores} threads / the machine's ceiling", "",
                      _table(["scene", *RAYSETS, "geomean"],
                             ratio_table(rows, "sightline TAB", cores, INDEPENDENT, cores)), ""]
            L += [f"## Threads: TA_B work efficiency, 1-thread CPU time / {cores}-thread total CPU time", "",
                  "Independent of the load: 1.00 means the threads did no extra work, so on an idle machine "
                  f"{cores} threads would run about {cores}x as fast (less whatever the cores share).", "",
                  _table(["scene", *RAYSETS, "geomean"], work_efficiency(rows, "sightline TAB", cores)), ""]
            L += [f"## Threads: Embree C API {cores} threads / 1 thread (for scale)", "",
                  _table(["scene", *RAYSETS, "geomean"], ratio_table(rows, "Embree C API", cores, "Embree C API", 1)), ""]
        L += ["## Build (sightline, default settings; targets: <= 2 s per million triangles on one core, "
              "<= 40 bytes per triangle)", "",
              "`build s` is the tree's own wall-clock figure on all cores; `CPU s per M` counts the CPU time "
              "of all the process's threads during that build, which the machine's load does not change; "
              "`1 core s per M` is the same tree built with `threads=1`, in that thread's CPU time: the median "
              "of three times in the run, the median of three builds at the scene's turn and one build in each "
              "of two rounds over all scenes after the last, so that a slow spell of the shared machine at one "
              "of them does not set the figure. `shuffled` is the one-core build of the same triangles in a "
              "random order (median of three, interleaved with the given order's builds): the scenes are "
              "generated in an order that follows space, as most meshes are, and a build that slows down "
              "where triangle ids do not follow space shows here; `speed shuffled / given` is the given "
              "order's time over the shuffled one's.", "",
              _table(["scene", "triangles", "build s", "s per M triangles", "CPU s per M triangles",
                      "1 core s per M triangles", "1 core s per M, shuffled", "speed shuffled / given",
                      "bytes per triangle"], build_table(rows)), ""]
        # The two variants of the triangle test, each against the default (precision_table)
        for variant, title, prose, names in (
                (FAST_T, "The triangle test's precision: float32 t against the plane in double",
                 "A tree built with `precise_t=False` takes a hit's t from the triangle's plane in float, as "
                 "Embree does, instead of the plane in double with its careful path for the hard cases (the "
                 "default). Hit or miss is the same watertight edge test's. Speed: float32 t over "
                 "the default, thread-CPU; t errors: relative, the worst of the four sets; wrong: disagree + "
                 "leaks over the four sets.", ("double", "float32")),
                (EXACT_EDGES, "The edge test's precision: exact edges against the float test",
                 "A tree built with `exact_edges=True` decides hit or miss as exact arithmetic does for the "
                 "given float32 ray and corners: an edge function within its rounding bound takes its exact "
                 "sign. The default keeps the float watertight test's sign, as Embree's robust mode, which a "
                 "ray passing within a fraction of an ulp of an edge may get wrong. Speed: exact edges over "
                 "the default, thread-CPU; wrong: disagree + leaks over the four sets.", ("float", "exact"))):
            table = precision_table(rows, variant)
            if table:
                base, other = names
                L += [f"## {title} (TA_B, 1 thread)", "", prose, "",
                      _table(["scene", *RAYSETS, "geomean", f"t err p99 {base}", f"t err p99 {other}",
                              f"t err max {base}", f"t err max {other}", f"wrong {base}", f"wrong {other}"], table), ""]
        lean = lean_table(rows)
        if lean:
            n = next(r["n_rays"] for r in rows if r["engine"] == LEAN)
            L += [f"## A tree for the rays it traces (`expected_rays={n}`, TA_B, 1 thread for rays)", "",
                  "The build stops where a split would cost more to build than it saves the rays the set "
                  "traces. `rays lean/full`: speed of the lean tree over the full one (thread-CPU, geomean "
                  "over the four sets). End to end: the build plus one set of rays, the number the lean tree "
                  "was built for, averaged over the four sets, wall clock (embreex: its scene commit plus "
                  "the same rays).", "",
                  _table(["scene", "build s full", "build s lean", "bytes/tri full", "bytes/tri lean",
                          "rays lean/full", "end to end s full", "end to end s lean", "end to end s embreex"],
                         lean), ""]
        L += ["## TA_B Mrays/s, 1 thread (thread-CPU time)", "",
              _table(["scene", *RAYSETS], speed_table(rows, "sightline TAB", 1, "mrays_cpu")), ""]
    L += ["## embreex Mrays/s, 1 thread (thread-CPU time)", "",
          _table(["scene", *RAYSETS], speed_table(rows, "embreex", 1, "mrays_cpu")), ""]
    L += ["## Errors, all scenes and ray sets", "",
          _table(["engine", "threads", "rays", "oracle rays", "ambiguous", "disagree", "false hits", "leaks",
                  "t err p99 (max over sets)", "t err max"], error_table(rows)), ""]
    sweep = [r for r in rows if r.get("sweep")]
    if sweep:
        L += ["## Build settings (TA_B, 1 thread)", "",
              _table(["scene", "rays", "settings", "Mrays/s CPU", "x embreex CPU", "build s", "bytes/tri", "disagree",
                      "false hits", "leaks", "t err p99", "t err max", "tree"],
                     [[r["scene"], r["rays"], r["settings"], r.get("mrays_cpu"), r.get("vs_embreex_cpu"), r["build_s"],
                       r["bytes_per_tri"], r["disagree"], r["false_hits"], r["leaks"], r.get("t_err_p99"),
                       r.get("t_err_max"), r["note"]] for r in sweep]), ""]
    if offset_rows:
        L += ["## Shadow-ray offset strategies (point light, against the intended answer)", "",
              "The intended answer starts at the exact surface point and ignores the source triangle. "
              "`rtg`: Ray Tracing Gems ch. 6 integer-ULP offset along the normal; `eps`: 1e-4 of the scene size "
              "along the normal; `none`: the float32 surface point itself.", "",
              _table(["scene", "offset", "engine", "rays", "wrong", "false shadow", "light leak", "ambiguous"],
                     [[r["scene"], r["offset"], r["engine"], r["rays"], r["wrong"], r["false_shadow"], r["light_leak"],
                       r["ambiguous"]] for r in offset_rows]), ""]
    L += bake_section(bake)
    L += ["## Every row", "",
          _table(["scene", "rays", "engine", "thr", "settings", "Mrays/s wall", "x embreex", "Mrays/s CPU", "x embreex CPU", "build s", "B/tri",
                  "oracle", "amb", "disagree", "false", "leaks", "t err p99", "t err max"],
                 [[r["scene"], r["rays"], r["engine"], r["threads"], r["settings"], r["mrays"], r.get("vs_embreex"),
                   r.get("mrays_cpu"), r.get("vs_embreex_cpu"), r["build_s"], r["bytes_per_tri"], r.get("oracle_rays"), r.get("ambiguous"), r.get("disagree"),
                   r.get("false_hits"), r.get("leaks"), r.get("t_err_p99"), r.get("t_err_max")]
                  for r in _main_rows(rows)]), ""]
    return "\n".join(L)


def plot(path, rows):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 6))
    markers = dict(camera="o", shadow_point="^", shadow_area="v", random="s")
    groups = defaultdict(list)
    for r in rows:
        if r["engine"] == INDEPENDENT:
            continue
        key = f"{r['engine']} x{r['threads']}" + (" (settings sweep)" if r.get("sweep") else "")
        groups[key].append(r)
    # tab20's strong shades first, then its light ones: thirteen engines and settings, each its own
    # colour (the default cycle has ten, and gave Embree's C API and sightline's float32 t one blue)
    palette = plt.get_cmap("tab20").colors
    palette = palette[0::2] + palette[1::2]
    for i, (key, rs) in enumerate(sorted(groups.items())):
        color = palette[i % len(palette)]
        for r in rs:
            # disagreements are scored on the oracle sample; false hits and leaks on closest-hit
            # sets come from every ray's float64-checked claim
            n = max(1, r.get("oracle_rays") or 0)
            every = n if r["rays"].startswith("shadow") else max(1, r["n_rays"])
            wrong = (r.get("disagree") or 0) / n + ((r.get("false_hits") or 0) + (r.get("leaks") or 0)) / every
            speed = r.get("mrays_cpu") or r["mrays"]
            a1.scatter(speed, max(wrong, 1e-7), color=color, marker=markers.get(r["rays"], "o"), s=14, alpha=0.7)
            p99 = r.get("t_err_p99")
            if p99 is not None and not math.isnan(p99):
                a2.scatter(speed, max(p99, 1e-12), color=color, marker=markers.get(r["rays"], "o"), s=14, alpha=0.7)
        a1.scatter([], [], color=color, label=key)
    for a in (a1, a2):
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel("Mrays/s (1 thread: thread-CPU time; higher is better)")
        a.grid(True, which="both", alpha=0.3)
    a1.set_ylabel("wrong answers per ray (1e-7 = none)")
    a2.set_ylabel("relative t error, p99")
    # below both panels, so that it hides no point
    fig.legend(*a1.get_legend_handles_labels(), fontsize=8, loc="lower center", ncol=4, frameon=False)
    a1.set_title("hit/miss errors vs speed  (o camera, ^ point, v area, s random)", fontsize=9)
    a2.set_title("t error vs speed", fontsize=9)
    fig.tight_layout(rect=(0, 0.17, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


if __name__ == "__main__":
    # Rewrite latest.md and the plot from latest.json (after changing this file, without re-running).
    folder = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
    with open(os.path.join(folder, "latest.json")) as f:
        saved = json.load(f)
    print(write(folder, saved["rows"], saved["offset_rows"], saved["info"], saved["bake"]))
