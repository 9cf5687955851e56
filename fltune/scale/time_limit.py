"""A wall-time limit per item on a Dask cluster: a hung item becomes a result, its worker is restarted.

Dask cannot interrupt a running task: cancelling a future only releases it on the scheduler, and the
worker's thread keeps executing the function (dask/distributed issue 391, task timeouts, is open;
dask/dask issue 1183 describes the workaround used here: restart the worker). So the limit is kept by
the client:

1. every item is one task; the task's first act on the worker is a *start event*
   (``get_client().log_event``, synchronous: the scheduler has it before the item's code runs, even if
   that code then holds the GIL and blocks the worker's event loop), which the client receives
   through ``Client.subscribe_topic`` and stamps with its own monotonic clock. The task's result
   comes back the same way (a pickled *result event*, sent before the task ends), not by fetching it
   from the worker: the worker may already be stuck in its next item, and a worker whose event loop
   is blocked cannot hand out its data;
2. the client waits on the futures with a short poll; an item still running ``timeout`` seconds after
   its *first* start (retries after a lost worker included) is cancelled and gets ``on_timeout(item,
   timeout)`` as its result;
3. the worker that ran it is restarted through its nanny (``Client.restart_workers``: the nanny asks
   the worker process to close and kills it after a grace period, so a worker stuck in native code
   goes too), in a background thread so the other workers' results keep flowing. The cluster keeps its
   capacity; other tasks that were queued on that worker are rescheduled by the scheduler. A worker
   without a nanny cannot be restarted: it is retired (``Client.retire_workers``), and the deployment
   (dask-jobqueue, Kubernetes) has to replace it.

The clock starts when the item starts, not when it is submitted: an item queued behind others is not
charged for the wait. Events stay in the scheduler's log of the run's own topic, bounded by
``distributed.admin.low-level-log-length`` (1000 events: the last ~500 items' rows).
"""

from __future__ import annotations

import threading
import time
import uuid
from typing import Any, Callable

__all__ = ["run_with_time_limit", "validate_timeout", "RESTART_TIMEOUT_S", "POLL_S"]

#: How long a worker restart may take (nanny kill with its grace period, new process, warm-up), s.
RESTART_TIMEOUT_S = 120.0
#: Poll period of the client's deadline check, s (a time limit is kept to within about this).
POLL_S = 0.25


def validate_timeout(value: Any, field: str, source: str | None = None) -> float:
    """A time limit in s: a finite number > 0 (InputError naming ``field`` otherwise)."""
    import math

    from fltune.errors import InputError
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value <= 0:
        raise InputError(f"must be a finite number of seconds > 0, got {value!r}", field=field,
                         source=source)
    return float(value)


def _run_started(fn: Callable, index: int, item: Any, topic: str) -> tuple[bool, Any]:
    """Worker side: announce the start of item ``index`` (synchronously), run ``fn(item)``, send its
    result as an event. Returns ``(True, None)`` when the result went out as an event, else
    ``(False, result)`` (the client then fetches it from the worker)."""
    import pickle

    from distributed import get_worker
    worker = get_worker()
    msg = {"index": int(index), "worker": worker.address}
    client = None
    try:
        from distributed import get_client
        client = get_client()
        client.log_event(topic, msg)               # returns once the scheduler has the event
    except Exception:                              # noqa: BLE001 - no client from this worker: async
        client = None
        worker.log_event(topic, msg)
    result = fn(item)
    if client is not None:
        try:
            client.log_event(topic, {"index": int(index), "result": pickle.dumps(result)})
            return True, None
        except Exception:                          # noqa: BLE001 - too big or unpicklable: fetch it
            pass
    return False, result


class _Restarter:
    """Restarts (or retires) workers in background threads; ``join`` before closing the client."""

    def __init__(self, client, stats: dict):
        self.client = client
        self.stats = stats
        self.threads: list[threading.Thread] = []

    def __call__(self, addresses: list[str]) -> None:
        t = threading.Thread(target=self._restart, args=(list(addresses),), daemon=True,
                             name="fltune-restart-worker")
        t.start()
        self.threads.append(t)

    def _restart(self, addresses: list[str]) -> None:
        known = set(self.client.scheduler_info(**_all_workers(self.client))["workers"])
        addresses = [a for a in addresses if a in known]
        if not addresses:
            return
        try:
            out = self.client.restart_workers(addresses, timeout=RESTART_TIMEOUT_S, raise_for_error=False)
            self.stats.setdefault("restarted_workers", []).extend(
                a for a, s in out.items() if s == "OK")
            bad = [a for a, s in out.items() if s != "OK"]
        except ValueError:                          # no nanny: nothing can restart it
            bad = addresses
            try:
                self.client.retire_workers(workers=addresses, close_workers=True)
            except Exception:                       # noqa: BLE001 - best effort
                pass
        except Exception:                           # noqa: BLE001 - the cluster went away: reported below
            bad = addresses
        if bad:
            self.stats.setdefault("workers_not_restarted", []).extend(bad)

    def join(self, timeout: float = RESTART_TIMEOUT_S) -> None:
        end = time.monotonic() + timeout
        for t in self.threads:
            t.join(max(0.0, end - time.monotonic()))


def _all_workers(client) -> dict:
    import inspect
    try:
        return {"n_workers": -1} if "n_workers" in inspect.signature(client.scheduler_info).parameters else {}
    except (TypeError, ValueError):  # pragma: no cover
        return {}


#: A finished task's result event arrives before its "finished" report; after this long without it,
#: s, the result is fetched from the worker (it was too big or unpicklable for an event).
RESULT_EVENT_GRACE_S = 5.0


def _late(done_at: dict, fut) -> bool:
    """Whether a finished future has waited ``RESULT_EVENT_GRACE_S`` for its result event."""
    t = done_at.setdefault(fut.key, time.monotonic())
    return time.monotonic() - t > RESULT_EVENT_GRACE_S


def run_with_time_limit(client, fn: Callable, items: list, timeout: float, *,
                        deliver: Callable[[int, Any], None],
                        on_timeout: Callable[[Any, float], Any],
                        on_lost: Callable[[Any, BaseException], Any] | None,
                        is_lost: Callable[[BaseException], bool], stats: dict,
                        poll: float = POLL_S) -> None:
    """Run ``fn`` over ``items`` on ``client``'s cluster, one task per item, each within ``timeout`` s.

    Parameters
    ----------
    client : distributed.Client
    fn : callable
        A picklable top-level function of one item.
    items : list
    timeout : float
        Wall-time limit per item, s, from the item's first start on a worker.
    deliver : callable
        ``deliver(index, result)`` for every item, in completion order (a timed-out item's result is
        ``on_timeout(item, timeout)``, a lost one's ``on_lost(item, exc)``).
    on_timeout, on_lost, is_lost : callable
        See :func:`fltune.scale.engine.map_ordered`.
    stats : dict
        Gets ``timed_out`` (indices), ``restarted_workers`` and ``workers_not_restarted`` (addresses).
    poll : float
        Deadline check period, s.
    """
    import pickle

    topic = f"fltune-start-{uuid.uuid4().hex}"
    first_start: dict[int, float] = {}
    ran_on: dict[int, set[str]] = {}
    sent: dict[int, bytes] = {}

    wake = threading.Event()

    def on_event(event) -> None:            # runs on the client's event-loop thread
        msg = event[1]
        i = int(msg["index"])
        if "result" in msg:
            sent.setdefault(i, msg["result"])
            wake.set()
            return
        first_start.setdefault(i, time.monotonic())
        ran_on.setdefault(i, set()).add(str(msg["worker"]))

    client.subscribe_topic(topic, on_event)
    restart = _Restarter(client, stats)
    stats["timed_out"] = []
    futures = {client.submit(_run_started, fn, i, item, topic, pure=False): i for i, item in enumerate(items)}
    pending = set(futures)
    for f in futures:
        f.add_done_callback(lambda _f: wake.set())
    fut_done_at: dict = {}
    try:
        while pending:
            wake.wait(poll)
            wake.clear()
            ready = [f for f in pending if futures[f] in sent or f.status in ("error", "cancelled")
                     or (f.status == "finished" and _late(fut_done_at, f))]
            for fut in sorted(ready, key=futures.get):
                pending.discard(fut)
                i = futures[fut]
                if i not in sent:
                    try:   # the task's own error or a lost worker (both from the scheduler), or a
                        by_event, result = fut.result(timeout=RESTART_TIMEOUT_S)   # result too big for an event
                    except Exception as exc:   # noqa: BLE001 - lost worker, or the task's own error
                        if on_lost is None or not is_lost(exc):
                            raise
                        by_event, result = False, on_lost(items[i], exc)
                    if by_event and i not in sent:
                        raise RuntimeError(f"the result of item {i} was sent but never arrived")
                if i in sent:
                    result = pickle.loads(sent.pop(i))
                fut.release()
                deliver(i, result)
            now = time.monotonic()
            for fut in [f for f in pending if not f.done()]:
                i = futures[fut]
                t0 = first_start.get(i)
                if t0 is None or now - t0 <= timeout:
                    continue
                fut.cancel()                 # release it on the scheduler first: no retry of a hung item
                pending.discard(fut)
                stats["timed_out"].append(i)
                restart(sorted(ran_on.get(i, ())))
                deliver(i, on_timeout(items[i], timeout))
        restart.join()                      # capacity back before the caller closes the cluster
    finally:
        if pending:                         # an error or an interrupt: abandon the rest (no waiting
            client.cancel(list(pending))    # for restarts: the caller closes the cluster anyway)
        try:
            client.unsubscribe_topic(topic)
        except Exception:                   # noqa: BLE001 - closing anyway
            pass
