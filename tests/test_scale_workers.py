"""How the engine cuts work into tasks, and the worker settings that decide a task's speed.

- guided batches (:func:`fltune.scale.engine._batches`): every item once, in order; sizes never grow;
  the tail is short, so neither of two workers waits long for the other;
- glibc's trim threshold (:mod:`fltune.scale.worker_env`): under the nanny's
  ``MALLOC_TRIM_THRESHOLD_=65536`` freed heap goes back to the OS at once; after
  ``relax_malloc_trim`` it stays (observed with glibc's own ``mallinfo2``, in a child process);
- fltune's LocalCluster workers run without that variable, without the profiler and with slower
  background monitors.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from fltune.scale import engine
from fltune.scale.worker_env import LOCAL_CLUSTER_CONFIG, TRIM_THRESHOLD_BYTES, relax_malloc_trim

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("n, workers", [(1, 2), (7, 2), (20, 2), (1057, 2), (1057, 3), (5000, 8)])
def test_guided_batches_cover_every_item_once_in_order_with_falling_sizes(n, workers):
    batches = engine._batches(list(range(100, 100 + n)), workers, None)
    flat = [pair for b in batches for pair in b]
    assert flat == list(enumerate(range(100, 100 + n)))            # every (index, item), once, in order
    sizes = [len(b) for b in batches]
    assert all(1 <= s <= engine.MAX_BATCH for s in sizes)
    assert all(a >= b for a, b in zip(sizes, sizes[1:]))           # guided: sizes never grow
    # the tail: once a worker takes the last batch, what the others still hold is at most that
    # worker's share of the remainder, i.e. the last batch is small against the total
    assert sizes[-1] <= max(1, -(-n // (engine.TASKS_PER_WORKER * workers)))
    if n >= 1000:
        assert sizes[-1] == 1 and len(batches) <= n // engine.MAX_BATCH + 6 * workers * engine.TASKS_PER_WORKER


def test_guided_batches_1057_samples_on_2_workers():
    """The figure quoted in the engine's docstring (64 x 13, then falling to 1: 30 tasks)."""
    sizes = [len(b) for b in engine._batches(list(range(1057)), 2, None)]
    assert sizes[:13] == [64] * 13 and sizes[13:17] == [57, 42, 32, 24] and sizes[-4:] == [1] * 4
    assert len(sizes) == 30


def test_fixed_batch_size_is_kept():
    assert [len(b) for b in engine._batches(list(range(10)), 2, 4)] == [4, 4, 2]
    assert [len(b) for b in engine._batches(list(range(3)), 2, 1)] == [1, 1, 1]


_TRIM_CHILD = r"""
import ctypes, sys
libc = ctypes.CDLL("libc.so.6")
class MI2(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in
                "arena ordblks smblks hblks hblkhd usmblks fsmblks uordblks fordblks keepcost".split()]
libc.mallinfo2.restype = MI2
libc.malloc.restype, libc.malloc.argtypes = ctypes.c_void_p, [ctypes.c_size_t]
libc.free.argtypes = [ctypes.c_void_p]

def returned():
    # 40 blocks of 100 kB: below the 128 KiB mmap threshold, so on the heap; freed top down
    blocks = [libc.malloc(100_000) for _ in range(40)]
    before = libc.mallinfo2().arena
    for b in reversed(blocks):
        libc.free(b)
    return before - libc.mallinfo2().arena      # heap bytes given back to the OS

from fltune.scale.worker_env import relax_malloc_trim
print(returned(), relax_malloc_trim(), returned())
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc only")
def test_relax_malloc_trim_keeps_freed_heap_under_the_nannys_setting():
    env = {**os.environ, "MALLOC_TRIM_THRESHOLD_": "65536",
           "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = subprocess.run([sys.executable, "-c", _TRIM_CHILD], env=env, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    before, state, after = out.stdout.split()
    assert state == "raised"
    assert int(before) >= 3_000_000          # 4 MB freed at the top of the heap: trimmed at once
    assert int(after) == 0                   # below the raised threshold: kept for the next sample


def test_relax_malloc_trim_states():
    assert relax_malloc_trim({}) == "unset"
    assert relax_malloc_trim({"MALLOC_TRIM_THRESHOLD_": str(TRIM_THRESHOLD_BYTES)}) == "kept"
    assert relax_malloc_trim({"MALLOC_TRIM_THRESHOLD_": str(4 * TRIM_THRESHOLD_BYTES)}) == "kept"


@pytest.mark.parametrize("inherited", [None, "65536"])
def test_fltunes_local_cluster_workers_run_with_its_settings(monkeypatch, inherited):
    """Without the variable in this process, the workers start without it (glibc's own thresholds);
    with it (set by the user, or left in os.environ by a plain Dask LocalCluster started earlier in
    this process: the nanny writes its pre-spawn variables there), the warm-up plugin raises it."""
    pytest.importorskip("distributed")
    if inherited is None:
        monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    else:
        monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", inherited)
    stats: dict = {}
    with engine._client("local", 2, stats) as client:
        seen = client.run(lambda: (os.environ.get("MALLOC_TRIM_THRESHOLD_"),
                                   __import__("dask").config.get("distributed.worker.profile.enabled"),
                                   __import__("dask").config.get("distributed.admin.tick.interval"),
                                   __import__("fltune.scale.engine").scale.engine._WORKER_STATE.get("malloc_trim")))
    assert stats["n_workers"] == 2 and stats["n_threads"] == 2
    tick = LOCAL_CLUSTER_CONFIG["distributed.admin.tick.interval"]
    state = "unset" if inherited is None else "raised"
    assert sorted(seen.values()) == [(inherited, False, tick, state)] * 2


def test_a_remote_scheduler_gets_smaller_batches():
    """A cluster behind an address may still be growing: its batches stay at most MAX_BATCH_REMOTE."""
    sizes = [len(b) for b in engine._batches(list(range(1057)), 2, None, engine.MAX_BATCH_REMOTE)]
    assert max(sizes) == engine.MAX_BATCH_REMOTE < engine.MAX_BATCH and sum(sizes) == 1057
    assert all(a >= b for a, b in zip(sizes, sizes[1:]))


def test_worker_caches_stay_bounded_over_many_unpickled_batches():
    """On a long-lived worker every batch arrives as a new params dict and every sample is a new
    perturbation: the runner's per-process cache keeps a bounded number of each, and an evicted
    entry is rebuilt equal (content keys, identity checks)."""
    import pickle

    from fltune.stages.verify import runner
    from verify_sabotage_sets import base_params
    runner._CACHE.clear()
    params = base_params()
    first = runner._base(params)
    for _ in range(3 * runner._MAX_BASE_IDS):
        copy_ = pickle.loads(pickle.dumps(params))       # what a worker sees per batch
        assert runner._base(copy_)[0] is first[0]         # same content: the same model object
    kinds = [k[0] for k in runner._CACHE]
    assert kinds.count("base-id") <= runner._MAX_BASE_IDS and kinds.count("base") == 1
    pert = {"payload.mass": 0.02, "link.youngs_modulus": 7.0e10}
    m1 = runner._model_for(params, pert)[0]
    for i in range(runner._MAX_PERTURBED + 5):
        runner._model_for(params, {"payload.mass": 0.01 + 1e-4 * i})
    assert [k[0] for k in runner._CACHE].count("pert") <= runner._MAX_PERTURBED
    m2 = runner._model_for(params, pert)[0]                # evicted, rebuilt
    same = lambda m: json.dumps(m.to_dict(), sort_keys=True, default=str)   # noqa: E731 (NaN-safe)
    assert m2 is not m1 and same(m2) == same(m1)
    runner._CACHE.clear()
