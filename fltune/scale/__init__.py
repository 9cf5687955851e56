"""Scale-out: design-space sweeps and Monte Carlo on Dask distributed.

- :mod:`fltune.scale.engine`: ``map_ordered`` (in-process, LocalCluster or an existing scheduler);
- :mod:`fltune.scale.sweep_file`: parse and validate a sweep file;
- :mod:`fltune.scale.grid`: grid product and latin-hypercube points;
- :mod:`fltune.scale.points`: one point through identify / design / verify -> one row;
- :mod:`fltune.scale.cache`: per-point result cache (resume);
- :mod:`fltune.scale.results`: CSV / JSON / Parquet writers and the pass/fail plot;
- :mod:`fltune.scale.sweep`: ``run_sweep`` (the pipeline behind ``fltune sweep``).

Nothing here imports dask at module import time (``fltune --help`` stays fast).
"""

from __future__ import annotations

__all__ = ["map_ordered", "use_scheduler", "run_sweep"]


def __getattr__(name):  # lazy re-exports
    if name in ("map_ordered", "use_scheduler"):
        from . import engine
        return getattr(engine, name)
    if name == "run_sweep":
        from .sweep import run_sweep
        return run_sweep
    raise AttributeError(name)
