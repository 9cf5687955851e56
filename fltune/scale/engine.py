"""The execution engine: ``map_ordered(fn, items)`` on Dask distributed, results in item order.

Three ways to run, one code path for the caller:

- ``scheduler="local"`` and ``workers`` None or 1: in this process, one item after the other (no
  scheduler, no extra process: the default of every command);
- ``scheduler="local"`` and ``workers=N`` (N >= 2): a :class:`distributed.LocalCluster` of N worker
  processes with one thread each, started for this call and torn down after it;
- ``scheduler="tcp://host:8786"`` (any Dask scheduler address): an existing cluster (``dask scheduler``
  + ``dask worker``, dask-jobqueue on SLURM/PBS, dask-kubernetes). The workers must have the same
  fltune installed.

Tasks are coarse: items are grouped into batches (one task each, sizes falling towards the end, see
:func:`_batches`), so that the scheduler's and the client's few ms per task stay small against the
work. The workers of fltune's own LocalClusters run with the settings of
:mod:`fltune.scale.worker_env` (glibc's own malloc thresholds, no statistical profiler, slower
background monitors). Worker start-up (imports of numpy, scipy, control, casadi, the simulator) is
paid once per worker process by a worker plugin (:class:`Warmup`), and the
per-process caches of the callee (e.g. the nominal model in :mod:`fltune.stages.verify.runner`) live as long
as the worker. A worker lost mid-task (killed, out of memory, node gone) is handled by the scheduler,
which reassigns its tasks to the other workers (up to ``distributed.scheduler.allowed-failures``
times, default 3); a task that keeps killing workers ends as ``on_lost(item, exc)``.

Determinism: ``fn`` is called once per item with nothing but the item, and the results are placed by
item index, so the output does not depend on the scheduler, the worker count, the batch size or the
completion order (as long as ``fn`` itself is a pure function of its item).

A time limit (``timeout=``, :mod:`fltune.scale.time_limit`): each item is one task; an item still
running ``timeout`` s after it started gets ``on_timeout(item, timeout)`` as its result, and the worker
that ran it is restarted through its nanny (Dask cannot interrupt a running function). With a time
limit, ``"local"`` without ``workers`` runs on a LocalCluster of one worker process instead of in this
process, so that a hung item can never hang the caller.
"""

from __future__ import annotations

import contextlib
import logging
import math
import time
from typing import Any, Callable, Iterable, Sequence

from fltune.errors import InputError

__all__ = ["map_ordered", "use_scheduler", "default_scheduler", "Warmup", "WARM_MODULES",
           "describe_scheduler", "run_sim_tasks"]

#: Modules a worker imports once at start-up (the heavy ones every task needs).
WARM_MODULES = ("numpy", "scipy.signal", "scipy.linalg", "control", "casadi", "fltune.model",
                "fltune.stages.design", "fltune.sim", "fltune.control", "fltune.stages.verify.runner",
                "fltune.scale.points")

#: Automatic batch size (guided self-scheduling, :func:`_batches`): each batch takes the remaining
#: items over ``TASKS_PER_WORKER`` times the worker count, so the first batches are large (little
#: per-task overhead) and the last ones small (the workers finish together).
TASKS_PER_WORKER = 2
#: Largest automatic batch: 64 Monte Carlo samples (about 0.6 s of work) keep the scheduler's and the
#: client's few ms per task under 1 %, and bound the work a lost worker takes with it.
MAX_BATCH = 64
#: Largest automatic batch on a scheduler address: a remote cluster may still be growing when the work
#: is cut (dask-jobqueue, adaptive scaling), so its batches stay small enough to spread over workers
#: that join later.
MAX_BATCH_REMOTE = 16
#: What the warm-up plugin registered by :func:`map_ordered` does about glibc's trim threshold
#: (:func:`fltune.scale.worker_env.relax_malloc_trim`); benchmarks turn it off to measure Dask's default.
RELAX_MALLOC_TRIM = True

_AMBIENT: dict[str, Any] = {"scheduler": None, "workers": None}

#: The ``stats`` of the last :func:`map_ordered` call in this process (benchmarks, diagnostics).
LAST_STATS: dict[str, Any] = {}


@contextlib.contextmanager
def use_scheduler(scheduler: str | None = None, workers: int | None = None):
    """Within the block, :func:`map_ordered` calls that name no scheduler use this one.

    This is how the CLI's ``--scheduler`` reaches library code that only knows ``jobs`` (e.g.
    :func:`fltune.stages.verify.run_verify`): ``with use_scheduler("tcp://host:8786"): run_verify(...)``.

    Parameters
    ----------
    scheduler : str, optional
        ``"local"`` or a scheduler address; None leaves the current setting.
    workers : int, optional
        Worker count for ``"local"``.
    """
    old = dict(_AMBIENT)
    if scheduler is not None:
        _AMBIENT["scheduler"] = scheduler
    if workers is not None:
        _AMBIENT["workers"] = workers
    try:
        yield
    finally:
        _AMBIENT.clear()
        _AMBIENT.update(old)


def default_scheduler() -> tuple[str, int | None]:
    """The ambient ``(scheduler, workers)`` (``("local", None)`` unless :func:`use_scheduler` set it)."""
    return (_AMBIENT["scheduler"] or "local"), _AMBIENT["workers"]


def validate_scheduler(scheduler: str) -> str:
    """``"local"`` or an address ``[tcp|tls|inproc|ucx]://host:port`` (InputError otherwise)."""
    s = str(scheduler).strip()
    if s == "local":
        return s
    if "://" not in s:
        s = "tcp://" + s
    proto, _, rest = s.partition("://")
    host, _, port = rest.rpartition(":")
    if proto not in ("tcp", "tls", "ucx", "ws", "wss") or not host or not port.isdigit() \
            or any(c.isspace() for c in host):
        raise InputError(f"must be 'local' or a Dask scheduler address like tcp://host:8786, got "
                         f"{scheduler!r}", field="--scheduler")
    return s


def _reachable(address: str, timeout: float = 5.0) -> None:
    """Fail fast (InputError) when nothing listens at a tcp:// address (a refused connection would
    otherwise cost the client's whole retry timeout)."""
    import socket
    proto, _, rest = address.partition("://")
    if proto != "tcp":
        return
    host, _, port = rest.rpartition(":")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
    except OSError as exc:
        raise InputError(f"cannot connect to the Dask scheduler at {address} ({exc.strerror or exc}); "
                         f"start one with 'dask scheduler' (docs/sweep.md)", field="--scheduler") from None


def scheduler_option(ctx, param, value):
    """click callback of ``--scheduler``: a bad value is a usage error (exit 2) before any work."""
    import click
    try:
        value = validate_scheduler(value)
        if value != "local":
            _reachable(value)
        return value
    except InputError as exc:
        raise click.BadParameter(exc.detail) from None


def describe_scheduler(scheduler: str | None, workers: int | None, n_items: int,
                       isolated: bool = False) -> str:
    """One line saying where the work will run (for stderr); ``isolated``: with a time limit (a
    "local" run without workers goes to one worker process, see :func:`map_ordered`)."""
    sched = scheduler or default_scheduler()[0]
    if sched == "local":
        if isolated and n_items >= 1 and (not workers or workers <= 1):
            return "one local Dask worker process"
        if not workers or workers <= 1 or n_items <= 1:
            return "in this process"
        return f"a local Dask cluster of {workers} worker processes"
    return f"the Dask scheduler at {sched}"


class _WarmupBase:
    """Worker start-up, once per worker process (a ``distributed.WorkerPlugin``).

    Parameters
    ----------
    modules : sequence of str
        Imported at start-up (default :data:`WARM_MODULES`).
    env : dict, optional
        Environment variables set on the worker unless already set (the BLAS thread counts).
    relax_malloc_trim : bool
        Raise glibc's trim threshold when the nanny set ``MALLOC_TRIM_THRESHOLD_`` low
        (:func:`fltune.scale.worker_env.relax_malloc_trim`); the worker's ``malloc_trim`` state says
        what was done.
    """

    name = "fltune-warmup"

    def __init__(self, modules: Sequence[str] = WARM_MODULES, env: dict | None = None,
                 relax_malloc_trim: bool = True):
        self.modules = tuple(modules)
        self.env = dict(env or {})
        self.relax_malloc_trim = bool(relax_malloc_trim)

    def setup(self, worker=None):
        import importlib
        import os

        from .worker_env import relax_malloc_trim
        for k, v in self.env.items():
            os.environ.setdefault(k, v)
        _WORKER_STATE["malloc_trim"] = relax_malloc_trim() if getattr(self, "relax_malloc_trim", True) \
            else "left"
        t = time.perf_counter()
        for m in self.modules:
            try:
                importlib.import_module(m)
            except ImportError:  # an optional module missing on this worker: the task will say so
                pass
        _WORKER_STATE["warmup_s"] = time.perf_counter() - t


_WORKER_STATE: dict[str, Any] = {}


def _warmup_class():
    from distributed import WorkerPlugin

    class Warmup(_WarmupBase, WorkerPlugin):
        pass
    Warmup.__module__ = __name__
    Warmup.__qualname__ = "Warmup"
    return Warmup


def __getattr__(name):
    if name == "Warmup":
        cls = _warmup_class()
        globals()["Warmup"] = cls
        return cls
    raise AttributeError(name)


def _run_batch(fn: Callable, batch: list) -> list:
    """Worker side: ``fn`` over one batch of ``(index, item)`` -> ``[(index, result)]``."""
    return [(i, fn(item)) for i, item in batch]


def _worker_info() -> dict:
    import os
    return {"pid": os.getpid(), "warmup_s": _WORKER_STATE.get("warmup_s"),
            "malloc_trim": _WORKER_STATE.get("malloc_trim")}


def _batches(items: list, n_workers: int, batch_size: int | None, cap: int | None = None) -> list[list]:
    """``(index, item)`` pairs in consecutive batches, one task each.

    ``n_workers``: the task slots (worker threads). ``batch_size`` given: batches of that size.
    Automatic (None): guided self-scheduling, each batch
    ``ceil(remaining / (TASKS_PER_WORKER * n_workers))`` items, at most ``cap`` (default
    :data:`MAX_BATCH`): sizes fall
    towards the end (for 1057 runs on 2 workers: 64 x 13, then 57, 42, 32, 24, ..., 1: 30 tasks),
    so that the last batches are short and no worker waits long for the other at the end.
    """
    indexed = list(enumerate(items))
    if batch_size is not None:
        b = max(1, int(batch_size))
        return [indexed[k:k + b] for k in range(0, len(indexed), b)]
    out, k, share = [], 0, TASKS_PER_WORKER * max(1, int(n_workers))
    cap = MAX_BATCH if cap is None else max(1, int(cap))
    while k < len(indexed):
        b = min(cap, max(1, math.ceil((len(indexed) - k) / share)))
        out.append(indexed[k:k + b])
        k += b
    return out


def _quiet_logs():
    for name in ("distributed", "distributed.worker", "distributed.scheduler", "distributed.nanny",
                 "distributed.core", "distributed.comm", "distributed.batched", "tornado"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def _local_config(timeout: float | None) -> dict:
    """dask config of fltune's LocalClusters: the worker settings of :mod:`fltune.scale.worker_env`,
    and with a time limit, a scheduler that sends a 1-thread worker one task at a time (a task queued
    on a worker behind a hung one would wait for its restart) and does not drop a worker whose event
    loop a hung task blocks (no heartbeat) before the time limit restarts it (a dropped hung worker
    could not be restarted)."""
    from .worker_env import LOCAL_CLUSTER_CONFIG
    cfg = dict(LOCAL_CLUSTER_CONFIG)
    if timeout is not None:
        cfg.update({"distributed.scheduler.worker-saturation": 1.0,
                    "distributed.scheduler.worker-ttl": f"{max(300.0, 2.0 * timeout + 60.0):.0f}s"})
    return cfg


@contextlib.contextmanager
def _client(scheduler: str, workers: int | None, stats: dict, timeout: float | None = None):
    """A connected ``distributed.Client`` (and its LocalCluster for ``"local"``), torn down after."""
    import os

    _quiet_logs()
    import dask
    from distributed import Client
    t0 = time.perf_counter()
    cluster = None
    env = {k: os.environ.get(k, "1") for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                               "MKL_NUM_THREADS")}
    try:
        if scheduler == "local":
            from distributed import LocalCluster
            with dask.config.set(_local_config(timeout)):
                cluster = LocalCluster(n_workers=max(1, int(workers or 1)), threads_per_worker=1,
                                       processes=True, dashboard_address=None, silence_logs=logging.CRITICAL)
            client = Client(cluster)
        else:
            _reachable(scheduler)
            try:
                client = Client(scheduler, timeout="15s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(f"cannot connect to the Dask scheduler at {scheduler} "
                                 f"({exc.__class__.__name__}: {str(exc).splitlines()[0][:120]})",
                                 field="--scheduler") from None
        try:
            client.register_plugin(__getattr__("Warmup")(env=env, relax_malloc_trim=RELAX_MALLOC_TRIM),
                                   name="fltune-warmup")
            info = client.scheduler_info(n_workers=-1) if _accepts_n_workers(client) else client.scheduler_info()
            stats["n_workers"] = len(info["workers"])
            stats["n_threads"] = sum(int(w.get("nthreads", 1) or 1) for w in info["workers"].values())
            stats["startup_s"] = time.perf_counter() - t0
            yield client
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()


def _accepts_n_workers(client) -> bool:
    import inspect
    try:
        return "n_workers" in inspect.signature(client.scheduler_info).parameters
    except (TypeError, ValueError):  # pragma: no cover
        return False


def map_ordered(fn: Callable[[Any], Any], items: Iterable[Any], *, scheduler: str | None = None,
                workers: int | None = None, progress: Callable[[int, Any], None] | None = None,
                on_result: Callable[[int, Any], None] | None = None,
                on_lost: Callable[[Any, BaseException], Any] | None = None,
                batch_size: int | None = None, stats: dict | None = None,
                timeout: float | None = None,
                on_timeout: Callable[[Any, float], Any] | None = None) -> list:
    """``[fn(item) for item in items]``, possibly on a Dask cluster, in item order.

    Parameters
    ----------
    fn : callable
        A picklable top-level function of one item (it runs on the workers).
    items : iterable
        Picklable items.
    scheduler : str, optional
        ``"local"`` (default, or the :func:`use_scheduler` setting) or a scheduler address.
    workers : int, optional
        ``"local"`` only: worker processes (None or 1: in this process, no cluster).
    progress : callable, optional
        ``progress(index, result)`` after each item finishes, in completion order.
    on_result : callable, optional
        ``on_result(index, result)`` after each item finishes (e.g. to cache it at once, so that an
        interrupted run loses nothing that finished), in completion order, in this process.
    on_lost : callable, optional
        ``on_lost(item, exc) -> result`` for an item whose task could not finish because its
        workers kept dying (``distributed.KilledWorker``) or the cluster went away; without it the
        exception propagates.
    batch_size : int, optional
        Items per task (default: guided, falling sizes of at most ``MAX_BATCH`` items on a local
        cluster and ``MAX_BATCH_REMOTE`` on a scheduler address, see :func:`_batches`).
    stats : dict, optional
        Filled with ``mode``, ``n_workers``, ``startup_s`` (cluster start / connection and worker
        warm-up), ``compute_s`` and ``n_tasks``; with a time limit also ``timed_out`` (item indices),
        ``restarted_workers`` and ``workers_not_restarted``.
    timeout : float, optional
        Wall-time limit per item, s (finite, > 0), from the item's first start on a worker. Each item
        is then one task (``batch_size`` is ignored), and ``"local"`` without ``workers`` runs on one
        worker process, never in this process. See :mod:`fltune.scale.time_limit`.
    on_timeout : callable, optional
        ``on_timeout(item, timeout) -> result`` for an item that ran out of time; without it such an
        item raises :class:`TimeoutError`.

    Returns
    -------
    list
        The results, ``results[i]`` for ``items[i]``.
    """
    items = list(items)
    stats = stats if stats is not None else {}
    LAST_STATS.clear()
    try:
        return _map_ordered(fn, items, scheduler, workers, progress, on_result, on_lost, batch_size, stats,
                            timeout, on_timeout)
    finally:
        LAST_STATS.update(stats)


def _timed_out(item, timeout: float):
    raise TimeoutError(f"timed out after {timeout:g} s")


def _map_ordered(fn, items, scheduler, workers, progress, on_result, on_lost, batch_size, stats,
                 timeout=None, on_timeout=None) -> list:
    amb_sched, amb_workers = default_scheduler()
    sched = validate_scheduler(scheduler or amb_sched)
    if workers is None and scheduler is None:
        workers = amb_workers
    if timeout is not None:
        from .time_limit import validate_timeout
        timeout = validate_timeout(timeout, "timeout")
    n = len(items)
    results: list = [None] * n
    if timeout is None and sched == "local" and (not workers or int(workers) <= 1 or n <= 1):
        stats.update(mode="in-process", n_workers=1, startup_s=0.0, n_tasks=n)
        t = time.perf_counter()
        for i, it in enumerate(items):
            results[i] = fn(it)
            if on_result:
                on_result(i, results[i])
            if progress:
                progress(i, results[i])
        stats["compute_s"] = time.perf_counter() - t
        return results
    if n == 0:
        stats.update(mode="empty", n_workers=0, startup_s=0.0, compute_s=0.0, n_tasks=0)
        return results
    stats["mode"] = "local-cluster" if sched == "local" else "scheduler"

    def deliver(i, r):
        results[i] = r
        if on_result:
            on_result(i, r)
        if progress:
            progress(i, r)

    with _client(sched, workers, stats, timeout) as client:
        if timeout is not None:
            from .time_limit import run_with_time_limit
            stats["n_tasks"] = n
            t = time.perf_counter()
            run_with_time_limit(client, fn, items, timeout, deliver=deliver,
                                on_timeout=on_timeout or _timed_out, on_lost=on_lost, is_lost=_is_lost,
                                stats=stats)
            stats["compute_s"] = time.perf_counter() - t
            return results
        from distributed import as_completed
        slots = stats.get("n_threads") or stats.get("n_workers") or int(workers or 1)
        batches = _batches(items, slots, batch_size, MAX_BATCH if sched == "local" else MAX_BATCH_REMOTE)
        stats["n_tasks"] = len(batches)
        t = time.perf_counter()
        futures = [client.submit(_run_batch, fn, b, pure=False) for b in batches]
        where = {f.key: b for f, b in zip(futures, batches)}
        try:
            for fut in as_completed(futures):
                try:
                    out = fut.result()
                except Exception as exc:   # noqa: BLE001 - decide below: lost worker or task error
                    if on_lost is None or not _is_lost(exc):
                        raise
                    out = [(i, on_lost(items[i], exc)) for i, _ in where[fut.key]]
                for i, r in out:
                    deliver(i, r)
        finally:
            client.cancel(futures)
        stats["compute_s"] = time.perf_counter() - t
    return results


def _is_lost(exc: BaseException) -> bool:
    """A task that did not finish because of the cluster, not because of its own code."""
    try:
        from distributed.scheduler import KilledWorker
    except ImportError:  # pragma: no cover
        KilledWorker = ()  # type: ignore[assignment]
    from concurrent.futures import CancelledError
    return isinstance(exc, (KilledWorker, CancelledError, OSError, TimeoutError)) or \
        type(exc).__name__ in ("KilledWorker", "FutureCancelledError", "CommClosedError")


def run_sim_tasks(fn: Callable, tasks: Sequence, jobs: int, progress: Callable | None) -> list:
    """Verify's simulations (:func:`fltune.stages.verify.runner._run_tasks`) on the engine.

    ``jobs`` > 1 asks for a local cluster of that many workers (the ``--jobs`` alias); the scheduler
    set by :func:`use_scheduler` (``--scheduler``) wins when it is an address. ``progress(1, label)``
    is called per finished task (verify's progress protocol).

    Parameters
    ----------
    fn : callable
        :func:`fltune.stages.verify.runner.execute_task`.
    tasks : sequence of SimTask
    jobs : int
        Worker processes for ``"local"`` (1: in this process, unless the ambient setting asks for
        more).
    progress : callable, optional
    """
    sched, amb_workers = default_scheduler()
    workers = int(jobs) if jobs and int(jobs) > 1 else amb_workers

    def tick(i, _result):
        if progress:
            t = tasks[i]
            progress(1, f"{t.scenario}/{t.run.key}")
    return map_ordered(fn, tasks, scheduler=sched, workers=workers, progress=tick)
