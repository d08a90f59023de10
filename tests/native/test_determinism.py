# SPDX-License-Identifier: GPL-3.0-or-later
"""Results do not depend on the thread count (bitwise), the build is deterministic across
build threads, and build options change the tree but not the answers."""
import threading

import numpy as np
import pytest

import nk_scenes
import sightline_kd as sk

FIELDS = ("t", "prim", "u", "v")


def same_hits(a, b):
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in FIELDS)


@pytest.mark.parametrize("name", ["soup", "box_city"])
def test_query_threads_do_not_change_results(scene_by_name, name, algorithm):
    s = scene_by_name(name)
    O, D = nk_scenes.random_rays(60_000, s.V.min(0), s.V.max(0), seed=61)
    tmax = np.random.default_rng(62).random(len(O)).astype(np.float32) * 2
    ref = s.tree.intersect(O, D, algorithm=algorithm, threads=1)
    ref_occ = s.tree.occluded(O, D, tmax=tmax, algorithm=algorithm, threads=1)
    assert ref.hit.sum() > 1000
    for threads in (2, 7, None):
        assert same_hits(s.tree.intersect(O, D, algorithm=algorithm, threads=threads), ref), threads
        assert np.array_equal(s.tree.occluded(O, D, tmax=tmax, algorithm=algorithm, threads=threads), ref_occ)


def test_more_threads_than_rays():
    V, T = nk_scenes.uv_sphere(8, 16)
    tree = sk.KDTree(V, T)
    O = np.array([[0, 0, 3], [0, 0, -3], [3, 3, 3]], np.float32)
    D = np.array([[0, 0, -1], [0, 0, 1], [1, 0, 0]], np.float32)
    ref = tree.intersect(O, D, threads=1)
    assert ref.prim[2] == -1 and ref.hit[:2].all()
    assert same_hits(tree.intersect(O, D, threads=7), ref)
    assert same_hits(tree.intersect(O[:1], D[:1], threads=7), tree.intersect(O[:1], D[:1], threads=1))


def test_build_threads_give_the_same_tree():
    V, T = nk_scenes.random_soup(20000, seed=3, size=0.05)  # large enough for parallel subtrees
    trees = [sk.KDTree(V, T, threads=n) for n in (1, 2, 7)]
    stats = [{k: v for k, v in t.stats.items() if k != "build_seconds"} for t in trees]
    assert stats[0] == stats[1] == stats[2]
    O, D = nk_scenes.random_rays(30_000, V.min(0), V.max(0), seed=63)
    ref = trees[0].intersect(O, D)
    assert all(same_hits(t.intersect(O, D), ref) for t in trees[1:])


def test_concurrent_queries_on_one_tree(scene_by_name):
    """Four Python threads query one tree at once (ctypes releases the GIL)."""
    s = scene_by_name("soup")
    O, D = nk_scenes.random_rays(40_000, s.V.min(0), s.V.max(0), seed=64)
    ref = s.tree.intersect(O, D, threads=1)
    out = [None] * 4

    def work(i):
        out[i] = s.tree.intersect(O, D, algorithm="ta_b", threads=2)

    workers = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert all(o is not None and same_hits(o, ref) for o in out)


OPTION_SETS = [
    {"perfect_splits": False},
    {"max_leaf_size": 8},
    {"traversal_cost": 1.0, "intersection_cost": 80.0, "empty_bonus": 0.5},   # pbrt
    {"traversal_cost": 15.0, "intersection_cost": 20.0},                        # Mitsuba
    {"empty_bonus": 0.0},
    {"max_depth": 6},
    {"max_depth": 1},
    {"expected_rays": 1000.0},
]


OPTION_SCENES = {
    "soup": lambda: nk_scenes.random_soup(3000, seed=8, size=0.08),
    "sphere": lambda: nk_scenes.uv_sphere(24, 48),
    "box_city": lambda: nk_scenes.boxes_mesh(nk_scenes.box_city_boxes(6)),
}


@pytest.mark.parametrize("name", sorted(OPTION_SCENES))
def test_build_options_change_the_tree_not_the_answers(name, algorithm):
    V, T = OPTION_SCENES[name]()
    default = sk.KDTree(V, T)
    O, D = nk_scenes.random_rays(10_000, V.min(0), V.max(0), seed=65)
    ref = default.intersect(O, D, algorithm=algorithm)
    ref_occ = default.occluded(O, D, tmax=0.5, algorithm=algorithm)
    assert ref.hit.sum() > 500
    base = default.stats
    for options in OPTION_SETS:
        tree = sk.KDTree(V, T, **options)
        st = tree.stats
        if (options.get("max_leaf_size") or options.get("max_depth") or options.get("intersection_cost") == 80.0
                or options.get("expected_rays")):
            # these must change the tree; the others may coincide with the default on some scenes
            assert (st["nodes"], st["triangle_refs"]) != (base["nodes"], base["triangle_refs"]), options
        assert st["max_depth"] <= options.get("max_depth", 100)
        assert same_hits(tree.intersect(O, D, algorithm=algorithm), ref), options
        assert np.array_equal(tree.occluded(O, D, tmax=0.5, algorithm=algorithm), ref_occ), options


def test_stats_report_is_consistent(scene_by_name):
    s = scene_by_name("sphere")
    st = s.tree.stats
    assert st["triangles"] == len(s.T) and st["degenerate_triangles"] == 0
    assert st["nodes"] == 2 * st["leaves"] - 1
    assert 0 <= st["empty_leaves"] < st["leaves"]
    assert st["triangle_refs"] >= len(s.T)
    # Empty children are not stored: one shared empty leaf stands for them all (kdtree.h).
    stored_nodes = st["nodes"] - st["empty_leaves"] + 1
    # Nodes, leaf lists, 12 bytes per vertex and 8 per triangle's corners (kdtree.h); the
    # sphere's corners lie within a 16-bit step of each other, so no vertex is stored twice.
    assert st["empty_leaves"] > 0 and st["bytes"] >= 8 * stored_nodes + 12 * len(s.V) + 8 * len(s.T)
    assert st["bytes"] <= 8 * stored_nodes + 4 * st["triangle_refs"] + 12 * len(s.V) + 8 * len(s.T)
    assert st["build_seconds"] >= 0 and st["sah_cost"] > 0
    assert np.allclose(st["bounds_min"], s.V.min(0)) and np.allclose(st["bounds_max"], s.V.max(0))
    assert set(sk.default_build_options()) == {"traversal_cost", "intersection_cost", "leaf_cost", "empty_bonus",
                                               "max_leaf_size", "max_depth", "perfect_splits", "threads",
                                               "expected_rays", "ray_box", "precise_t", "duplicate_cost",
                                               "exact_edges"}


def test_a_tree_says_what_it_was_built_with():
    V, T = nk_scenes.random_soup(200, seed=5)
    tree = sk.KDTree(V, T, exact_edges=True, leaf_cost=2.0, threads=1)
    expected = dict(sk.default_build_options(), exact_edges=True, leaf_cost=2.0, threads=1)
    assert tree.options == expected
    tree.options["exact_edges"] = False  # a copy: the tree's own stays
    assert tree.options["exact_edges"] is True
    lo, hi = (-1.0, -2.0, -3.0), (1.0, 2.0, 0.1)
    lo32, hi32 = sk.KDTree(V, T, ray_box=(lo, hi)).options["ray_box"]
    # Rounded outward to float32 (the box still holds every segment), and no further.
    assert all(a < b and b - a < 1e-6 for a, b in zip(lo32, lo)) and all(a > b and a - b < 1e-6 for a, b in zip(hi32, hi))
    assert sk.KDTree(V, T).options["ray_box"] is None
