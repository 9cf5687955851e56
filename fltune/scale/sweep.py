"""``run_sweep``: sweep file -> points -> rows (cached as they finish) -> CSV / JSON / Parquet / PNG.

The pipeline behind ``fltune sweep`` (docs/sweep.md). Points run through
:func:`fltune.scale.engine.map_ordered` (in-process, a LocalCluster or an existing Dask scheduler);
each finished row goes to the cache at once, so an interrupted sweep loses nothing that finished and
``resume=True`` runs only the rest. Rows come out in point order whatever ran them.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

__all__ = ["SweepResult", "run_sweep", "point_tasks"]


@dataclass
class SweepResult:
    rows: list[dict]
    columns: list[str]
    files: dict[str, Path]
    n_cached: int = 0
    stats: dict = field(default_factory=dict)

    def count(self, status: str) -> int:
        return sum(1 for r in self.rows if r.get("status") == status)

    @property
    def exit_code(self) -> int:
        """0 when every point ran (whatever its verdict), 1 when a point failed."""
        return 1 if self.count("failed") else 0


def point_tasks(spec) -> list:
    """The :class:`~fltune.scale.points.PointTask` of every point, in point order."""
    from .grid import sweep_points
    from .points import PointTask, test_faults
    from .sweep_file import set_path
    faults = test_faults()      # TEST-ONLY hook (points.TEST_FAULT_ENV); empty in normal use
    tasks = []
    for i, values in enumerate(sweep_points(spec)):
        robot = copy.deepcopy(spec.robot_dict)
        for path, v in values.items():
            set_path(robot, path, copy.deepcopy(v))
        tasks.append(PointTask(index=i, values=dict(values), robot=robot, stage=spec.stage,
                               modes=spec.modes, design=dict(spec.design), verify=dict(spec.verify),
                               source=f"{spec.robot_path} (sweep point {i})", test_fault=faults.get(i)))
    return tasks


def _lost(task, exc) -> dict:
    from .points import failed_row
    return failed_row(task, f"worker lost: {type(exc).__name__}: {' '.join(str(exc).split())[:200]}")


def _timed_out(task, timeout_s: float) -> dict:
    from .points import timed_out_row
    return timed_out_row(task, timeout_s)


def _default_metric(rows: list[dict], stage: str) -> str:
    for m in (("damping_ratio", "first_mode_hz") if stage != "identify" else ("first_mode_hz",)):
        if any(isinstance(r.get(m), float) for r in rows):
            return m
    return "first_mode_hz"


def run_sweep(spec, output, *, scheduler: str = "local", workers: int | None = None, resume: bool = False,
              cache_dir=None, plot: bool = True, progress: Callable[[int, int, dict], None] | None = None,
              timeout_s: float | None = None) -> SweepResult:
    """Run a validated sweep and write its results.

    Parameters
    ----------
    spec : SweepSpec
        From :func:`fltune.scale.sweep_file.load_sweep`.
    output : path
        ``RESULTS.csv`` (or a stem): writes RESULTS.csv, RESULTS.json, RESULTS.png and, when pyarrow is
        importable, RESULTS.parquet.
    scheduler, workers
        Where the points run (:func:`fltune.scale.engine.map_ordered`).
    resume : bool
        Take the rows already in the cache instead of running their points again.
    cache_dir : path, optional
        Per-point cache (default ``RESULTS.cache/`` beside the output).
    plot : bool
        Write the PNG.
    progress : callable, optional
        ``progress(done, total, row)`` after each point (cached points first).
    timeout_s : float, optional
        Wall-time limit per point, s (``--timeout``); default the sweep file's ``timeout_s``, else
        :func:`fltune.scale.sweep_file.default_timeout_s` of the stage. A point still running after it
        is a ``failed`` row ("timed out after N s"), not cached, and its worker is restarted; the
        points always run in worker processes (one, without ``workers``), never in this process.

    Returns
    -------
    SweepResult
    """
    from .cache import SweepCache
    from .engine import map_ordered
    from .points import point_hash, run_point
    from . import results as R

    paths = R.output_paths(output)
    cache = SweepCache(cache_dir if cache_dir is not None else paths["cache"])
    tasks = point_tasks(spec)
    keys = [point_hash(t) for t in tasks]
    rows: list[dict | None] = [None] * len(tasks)
    if resume:
        for i, k in enumerate(keys):
            cached = cache.get(k)
            if cached is not None:
                rows[i] = {**tasks[i].values, **{c: v for c, v in cached.items() if c not in tasks[i].values}}
    n_cached = sum(r is not None for r in rows)
    todo = [i for i, r in enumerate(rows) if r is None]
    done = [n_cached]
    if progress and n_cached:
        progress(n_cached, len(tasks), {})

    def store(j: int, row: dict) -> None:
        i = todo[j]
        rows[i] = row
        cache.put(keys[i], row, axes=list(tasks[i].values))

    def tick(j: int, row: dict) -> None:
        done[0] += 1
        if progress:
            progress(done[0], len(tasks), row)

    from .sweep_file import effective_timeout_s
    limit = effective_timeout_s(spec, timeout_s)
    stats: dict[str, Any] = {"timeout_s": limit}
    map_ordered(run_point, [tasks[i] for i in todo], scheduler=scheduler, workers=workers,
                on_result=store, progress=tick, on_lost=_lost, batch_size=1, stats=stats,
                timeout=limit, on_timeout=_timed_out)
    stats["timed_out"] = [todo[j] for j in stats.get("timed_out", [])]   # point indices
    final = [r for r in rows if r is not None]
    cols = R.columns_of(final, spec.axis_paths)
    meta = {"sweep": {"source": spec.source, "name": spec.name, "robot": str(spec.robot_path),
                      "stage": spec.stage, "axes": spec.axis_paths, "sampling": spec.sampling,
                      "modes": spec.modes, "design": spec.design, "verify": spec.verify,
                      "timeout_s": limit},
            "n_points": len(final),
            "counts": {s: sum(1 for r in final if r.get("status") == s) for s in ("ok", "refused", "failed")}}
    files = {"csv": R.write_csv(paths["csv"], final, cols),
             "json": R.write_json(paths["json"], final, cols, meta)}
    pq = R.write_parquet(paths["parquet"], final, cols)
    if pq is not None:
        files["parquet"] = pq
    if plot:
        axes = spec.plot.get("axes") or spec.axis_paths[:2]
        metric = spec.plot.get("metric") or _default_metric(final, spec.stage)
        png = R.plot_sweep(paths["png"], final, axes, metric, title=spec.name or Path(spec.source).name)
        if png is not None:
            files["png"] = png
    return SweepResult(final, cols, files, n_cached, stats)
