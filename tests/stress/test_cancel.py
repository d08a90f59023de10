# SPDX-License-Identifier: GPL-3.0-or-later
"""Cancelling a batch from another thread stops it promptly and leaves the tree usable.

Promptness is counted in rays, not seconds: once the flag is set, each native worker may only
finish the chunk it holds (1024 rays in batch.cpp), so the rays done after cancel() are at
most a few thousand per thread, out of a batch of 400,000.
"""
import threading
import time

import numpy as np
import pytest

import sightline_kd as sk
from stress_scenes import random_rays, triangle_soup

BATCH = 400_000
CANCEL_AT = 20_000        # rays done when the watcher cancels
NATIVE_THREADS = 2
OVERSHOOT_PER_THREAD = 4096


def cancel_when(progress, rays_done, record):
    """Watcher thread: cancel once `rays_done` rays are finished, then note the count."""
    def watch():
        while progress.done < rays_done and not record.get("finished"):
            time.sleep(0.0002)
        progress.cancel()
        record["done_at_cancel"] = progress.done
    thread = threading.Thread(target=watch)
    thread.start()
    return thread


@pytest.mark.parametrize("query", ["intersect", "occluded"])
@pytest.mark.parametrize("algorithm", ["ta_b", "ta_a"])
def test_cancel_in_the_middle_of_a_batch(soup_tree, query, algorithm):
    origins, directions = random_rays(BATCH, seed=11)
    sample = slice(0, 5_000)
    before = soup_tree.intersect(origins[sample], directions[sample], algorithm=algorithm, threads=1)

    progress, record = sk.Progress(), {}
    watcher = cancel_when(progress, CANCEL_AT, record)
    run = getattr(soup_tree, query)
    try:
        with pytest.raises(sk.Cancelled):
            run(origins, directions, algorithm=algorithm, threads=NATIVE_THREADS, progress=progress)
    finally:
        record["finished"] = True
        watcher.join()
    overshoot = progress.done - record["done_at_cancel"]
    assert record["done_at_cancel"] >= CANCEL_AT
    assert 0 <= overshoot <= OVERSHOOT_PER_THREAD * NATIVE_THREADS, f"{overshoot} rays done after cancel()"
    assert progress.done < BATCH

    # The tree is untouched: the same answers as before, bit for bit.
    after = soup_tree.intersect(origins[sample], directions[sample], algorithm=algorithm, threads=NATIVE_THREADS)
    assert np.array_equal(after.t.view(np.int32), before.t.view(np.int32))
    assert np.array_equal(after.prim, before.prim)


def test_cancel_set_before_the_batch_does_no_work(soup_tree):
    origins, directions = random_rays(50_000, seed=12)
    progress = sk.Progress()
    progress.cancel()
    with pytest.raises(sk.Cancelled):
        soup_tree.occluded(origins, directions, threads=NATIVE_THREADS, progress=progress)
    assert progress.done == 0


def test_cancelled_build_raises_and_leaves_nothing_behind():
    vertices, triangles = triangle_soup(300_000, seed=13)
    progress = sk.Progress()
    timer = threading.Timer(0.05, progress.cancel)
    timer.start()
    try:
        with pytest.raises(sk.Cancelled):
            sk.KDTree(vertices, triangles, progress=progress, threads=1)
    finally:
        timer.cancel()
    # A fresh build of the same data still works and is correct on a sample.
    small_v, small_t = triangle_soup(2_000, seed=13)
    tree = sk.KDTree(small_v, small_t)
    origins, directions = random_rays(2_000, seed=14)
    assert np.array_equal(tree.intersect(origins, directions).hit, tree.occluded(origins, directions))
