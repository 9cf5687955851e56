"""The settings of a worker process that decide how fast fltune's tasks run on it.

fltune's tasks are CPU-bound Python and small numpy arrays (a Monte Carlo sample allocates and frees
thousands of them); they move a few kB of data each. Three of Dask's defaults, chosen for workers
that hold large arrays, cost such tasks measurable CPU:

- **glibc's trim threshold.** The nanny starts every worker with ``MALLOC_TRIM_THRESHOLD_=65536``
  (``distributed.nanny.pre-spawn-environ``), so that freed memory goes back to the operating system
  quickly. It also turns off glibc's dynamic thresholds, and the heap is then trimmed and regrown many
  times per sample: a Monte Carlo sample takes 8-9 % more CPU under it
  (``tests/benchmarks/bench_monte_carlo.py`` prints both in the same run).
  fltune's local clusters start their workers without it, and on any other worker (``dask worker``,
  dask-jobqueue) the warm-up plugin raises the threshold to :data:`TRIM_THRESHOLD_BYTES` with
  ``mallopt`` when it finds the variable set (also on a local worker that inherited it from the process
  starting the cluster: Dask's nanny writes its pre-spawn variables into that process's ``os.environ``).
- **the statistical profiler.** Every 10 ms it walks the task thread's stack for the dashboard. fltune's
  local clusters have no dashboard and turn it off; on other clusters it is the cluster's setting
  (docs/sweep.md says how to turn it off).
- **the background monitors.** An idle LocalCluster of 2 workers spends about 3 % of a core in its
  client process (scheduler, nannies) and 2-2.5 % in each worker on event-loop ticks (every 20 ms),
  system monitors (every 500 ms, for the dashboard) and memory monitors (every 100 ms); on a machine
  whose every core runs a worker, that time is taken from the tasks. fltune's local clusters tick
  every 200 ms, sample the system every 2 s and the memory every 500 ms, which cuts that background
  to less than half (the same benchmark prints it).

Nothing here changes a result: a task's output is a function of its input alone.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

__all__ = ["LOCAL_CLUSTER_CONFIG", "TRIM_THRESHOLD_BYTES", "relax_malloc_trim"]

#: dask config of the LocalClusters fltune starts (``--workers N``, ``--jobs N``)
LOCAL_CLUSTER_CONFIG = {
    # None unsets a pre-spawn variable (distributed.nanny._get_env_variables): glibc's own dynamic
    # thresholds, as in the in-process run
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "200ms",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "500ms",
}

#: trim threshold set by :func:`relax_malloc_trim`, bytes: at most this much free heap kept per worker
#: (glibc's dynamic trim threshold reaches 2 x its mmap threshold, 64 MiB on 64-bit; ``mallopt`` leaves
#: the mmap threshold at its fixed 128 KiB, which costs these tasks nothing measurable)
M_TRIM_THRESHOLD = -1
TRIM_THRESHOLD_BYTES = 32 * 1024 * 1024


def relax_malloc_trim(environ=None) -> str:
    """Raise glibc's trim threshold in this process when ``MALLOC_TRIM_THRESHOLD_`` set it low.

    Parameters
    ----------
    environ : mapping, optional
        The environment to read (default ``os.environ``).

    Returns
    -------
    str
        What was done: ``"unset"`` (the variable is not set: glibc's defaults, nothing to do),
        ``"kept"`` (set at or above :data:`TRIM_THRESHOLD_BYTES`), ``"raised"``, or ``"unavailable"``
        (not glibc, or ``mallopt`` refused).
    """
    env = os.environ if environ is None else environ
    value = env.get("MALLOC_TRIM_THRESHOLD_")
    if value is None:
        return "unset"
    try:
        if int(str(value).strip()) >= TRIM_THRESHOLD_BYTES:
            return "kept"
    except ValueError:
        pass
    if not sys.platform.startswith("linux"):
        return "unavailable"
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return "unavailable"
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    return "raised" if mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES) == 1 else "unavailable"
