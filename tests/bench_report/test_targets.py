# SPDX-License-Identifier: GPL-3.0-or-later
"""bench/targets.py: each target's standing is counted from a run's rows, not written by hand.
Rows made here with known ratios must give the counts and ranges the table states."""
from bench import report, targets

SCENES = ("balls-10k", "tree-7k")


def ray_row(scene, rays, engine, threads, mrays):
    return dict(scene=scene, rays=rays, engine=engine, threads=threads, mrays=mrays, mrays_cpu=mrays, n_rays=1000,
                triangles=10000, build_s=0.01, bytes=None, bytes_per_tri=None)


def run_rows():
    """TA_B at 1.2x embreex on camera rays and 0.5x on the rest; the C API at twice embreex; TA_A
    at half TA_B one ray at a time (2.0x: met); 2 threads at 1.9x one on balls, 1.5x on tree."""
    rows = []
    for s in SCENES:
        for rs in report.RAYSETS:
            tab = 1.2 if rs == "camera" else 0.5
            rows += [ray_row(s, rs, "embreex", 1, 1.0), ray_row(s, rs, "Embree C API", 1, 2.0),
                     ray_row(s, rs, "sightline TAB", 1, tab), ray_row(s, rs, "sightline TABSINGLE", 1, tab),
                     ray_row(s, rs, "sightline TAA", 1, tab / 2.0),
                     ray_row(s, rs, "sightline TAB", 2, tab * (1.9 if s == "balls-10k" else 1.5)),
                     ray_row(s, rs, report.INDEPENDENT, 2, tab * 1.95)]
    # the build figures ride on the first TA_B row of each scene (report.build_table)
    for s, one_core, size in (("balls-10k", 0.015, 24.5), ("tree-7k", 0.025, 41.0)):
        first = next(r for r in rows if r["scene"] == s and r["engine"] == "sightline TAB" and r["threads"] == 1)
        first.update(bytes=int(size * 10000), bytes_per_tri=size, build_cpu_s=one_core, build_1core_s=one_core,
                     build_1core_shuffled_s=one_core * 1.1)
    return rows


def find(table, words):
    """The one row whose target names `words`."""
    rows = [row for row in table if words in row[0]]
    assert len(rows) == 1, (words, table)
    return rows[0]


def test_each_target_is_counted_from_the_rows():
    bake = dict(cycles_s=10.0, operator=True, operator_1_s=0.1, library_s=0.5)
    table = targets.targets_table(run_rows(), cores=2, bake=bake)
    embreex = find(table, "embreex")
    assert embreex[2] == "no: 2 of 8 sets"  # only the camera sets reach 1.0
    assert "per set 0.50 to 1.20" in embreex[1] and "camera 1.20" in embreex[1]
    c_api = find(table, "C API")  # TA_B at 0.6x and 0.25x of it
    assert c_api[2].startswith("no: 2 of 8 sets") and "camera on 2, point-light shadows on 0" in c_api[2]
    taa = find(table, "TA_A")
    assert taa[2].startswith("yes: 8 of 8 sets one ray at a time") and "(geomean 2.00)" in taa[1]
    threads = find(table, "2 threads")
    assert threads[2] == "no: 1 of 2 scenes"
    assert "at 1.8 or more on 2" in threads[1]
    build = find(table, "build")
    assert build[2] == "no: 1 of 2 scenes" and "above 2: tree-7k 2.50" in build[1]
    assert find(table, "bytes per triangle")[2].startswith("no: 1 of 2")
    assert find(table, "bake")[2] == "no: 1 of 2 paths"  # the operator 100x, the library 20x


def test_a_run_without_some_engines_leaves_their_targets_out():
    rows = [r for r in run_rows() if r["engine"] in ("embreex", "sightline TAB") and r["threads"] == 1]
    table = targets.targets_table(rows, cores=1, bake=None)
    names = [row[0] for row in table]
    assert names[0].startswith("TA_B, 1 thread, >= 1.0x embreex")
    assert not any("C API" in n or "TA_A" in n or "threads" in n or "bake" in n for n in names)
    section = targets.targets_section(rows, cores=1)
    assert section[0] == "## Targets" and section[4].startswith("| target | measured | met |")
