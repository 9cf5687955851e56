"""``fltune tune`` on both cores: work that does not wait for the adopted verify runs in forked children.

A forked child inherits everything the parent has built (imports, compiled CasADi functions, the model),
so it starts in milliseconds, unlike a spawned worker (``--jobs``), which pays the imports again. What
runs beside the adopted set's design and verify (docs/performance.md, "fltune tune"):

- the other gains' design (``design (other gains)``), from the identified model, when the process
  is still single-threaded (:func:`single_threaded`: an SDP solver's thread pool does not survive a
  fork; otherwise it runs after the adopted design, as in the serial route);
- the other gains' nominal verify (``verify (other gains)``) and the design plots of the adopted set
  (the report's first figures, drawn from the set as ``fltune verify`` draws them), while the adopted
  set's scenarios run;
- half of the report's verify figures, while the parent draws the other half.

Every child computes what the serial route computes, from the same inputs, with the same code: the
numbers, the verdicts and the report are the same (tests/test_tune_speed.py compares the route with
the serial one and with the tree before the change, ``git merge-base HEAD main``).
``FLTUNE_TUNE_PARALLEL=0`` selects the serial route; it is also used when fork is not available, with
``--jobs`` > 1 and with a Dask scheduler.
"""

from __future__ import annotations

import contextlib
import os
import time
from typing import Any, Callable

__all__ = ["Background", "parallel_enabled", "single_threaded", "shared_map", "PARALLEL_ENV"]

#: environment variable: "0" selects tune's serial route
PARALLEL_ENV = "FLTUNE_TUNE_PARALLEL"


def parallel_enabled(jobs: int, scheduler: str) -> bool:
    """Whether tune may fork: fork exists, ``--jobs 1`` and the local scheduler, not switched off."""
    import multiprocessing
    if os.environ.get(PARALLEL_ENV, "1").strip() in ("0", "false", "no", "off"):
        return False
    from fltune.scale.engine import default_scheduler
    if int(jobs) != 1 or str(scheduler) != "local" or default_scheduler() != ("local", None):
        return False
    return "fork" in multiprocessing.get_all_start_methods()


def single_threaded() -> bool:
    """Whether this process runs one thread only (Linux: ``/proc/self/task``; False when unknown).

    A thread pool does not survive a fork: Clarabel's (rayon, through faer) waits forever in a child
    forked after the pool started. Work that solves an SDP (a design) is forked only from a
    single-threaded process; verify and the plots use no thread pool."""
    try:
        return len(os.listdir("/proc/self/task")) == 1
    except OSError:
        return False


@contextlib.contextmanager
def _child_signals():
    """The child's signal dispositions from the fork on (SIGINT ignored, SIGTERM default): set in the
    parent around the fork, so that a SIGTERM from :meth:`Background.cancel` that arrives before the
    child runs ``_child`` (still in multiprocessing's bootstrap) does not reach tune's handler there and
    print a traceback. Main thread only (signal.signal); otherwise nothing is changed."""
    import signal
    import threading
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old_int = signal.signal(signal.SIGINT, signal.SIG_IGN)
    old_term = signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old_term)
        signal.signal(signal.SIGINT, old_int)


def _child(conn, fn: Callable, args: tuple, kwargs: dict) -> None:
    # the parent owns the interrupt (Ctrl-C reaches the whole process group): the child ignores
    # SIGINT and dies quietly on the SIGTERM of the parent's cancel(), instead of printing a
    # traceback from tune's inherited handlers (review F3). _child_signals set the same in the
    # parent around the fork (the bootstrap window); here it also holds for a fork from a thread.
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    t0 = time.perf_counter()
    try:
        out: tuple = (True, fn(*args, **kwargs), time.perf_counter() - t0)
    except BaseException as exc:  # noqa: BLE001 - handed to the parent, which raises it
        out = (False, exc, time.perf_counter() - t0)
    try:
        conn.send(out)
    except Exception as exc:  # noqa: BLE001 - an unpicklable value or exception
        conn.send((False, RuntimeError(f"tune: background step failed: {type(exc).__name__}: {exc}; "
                                       f"{type(out[1]).__name__}: {out[1]}"), out[2]))
    finally:
        conn.close()


class Background:
    """``fn(*args, **kwargs)`` in a forked child process; :meth:`result` returns its value (or raises
    its exception) in the parent.

    The value travels back pickled through a pipe (PNG bytes, dicts, strings: small). The child sees
    the parent's state at the moment of the fork and nothing later.
    """

    def __init__(self, fn: Callable, *args, **kwargs):
        import multiprocessing
        ctx = multiprocessing.get_context("fork")
        self._recv, send = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=_child, args=(send, fn, args, kwargs), daemon=True)
        with _child_signals():
            self._proc.start()
        send.close()
        self._done: tuple | None = None
        self.seconds = float("nan")     # the child's own wall time for fn

    def result(self) -> Any:
        """Wait for the child; its return value, or its exception raised here."""
        if self._done is None:
            try:
                self._done = self._recv.recv()
            except EOFError:
                self._proc.join()
                self._done = (False, RuntimeError(f"tune: a background step died (exit code "
                                                  f"{self._proc.exitcode})"), float("nan"))
            finally:
                self._recv.close()
            self._proc.join()
        ok, value, self.seconds = self._done
        if not ok:
            raise value
        return value

    def cancel(self) -> None:
        """Stop the child if it still runs (an interrupted or failed tune)."""
        if self._done is None and self._proc.is_alive():
            self._proc.terminate()      # the child inherited tune's SIGTERM handler: may not exit at once
            self._proc.join(timeout=2)
            if self._proc.is_alive():
                self._proc.kill()
        self._proc.join(timeout=5)


def shared_map(fn: Callable, tasks, progress: Callable | None = None) -> list:
    """``[fn(t) for t in tasks]`` on both cores: this process and one forked child take the next task
    from a shared counter until none is left (so a child that shares its core with other work takes
    fewer). Results in task order; each task's result does not depend on which process ran it.

    ``progress(1, label)`` as verify's protocol: per task of this process as it finishes, the child's
    when they arrive.
    """
    import multiprocessing
    tasks = list(tasks)
    n = len(tasks)
    if n < 4:
        out = []
        for t in tasks:
            out.append(fn(t))
            _tick(progress, t)
        return out
    counter = multiprocessing.get_context("fork").Value("q", 0)

    def take() -> int:
        with counter.get_lock():
            i = counter.value
            counter.value = i + 1
        return i

    def work() -> dict:
        got = {}
        while (i := take()) < n:
            got[i] = fn(tasks[i])
        return got
    child = Background(work)
    mine: dict = {}
    try:
        while (i := take()) < n:
            mine[i] = fn(tasks[i])
            _tick(progress, tasks[i])
        theirs = child.result()
    finally:
        child.cancel()
    for i in sorted(theirs):
        _tick(progress, tasks[i])
    return [mine[i] if i in mine else theirs[i] for i in range(n)]


def _tick(progress, task) -> None:
    if progress:
        progress(1, f"{getattr(task, 'scenario', '')}/{getattr(getattr(task, 'run', None), 'key', '')}")
