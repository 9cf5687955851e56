"""``fltune sweep SWEEP.yaml``: a design-space sweep (grid or latin hypercube) on Dask, one row per point.

Exit codes: 0 every point ran (whatever its verdict), 1 a point failed (crashed, timed out or lost), 2 a bad
sweep file, 130 interrupted (the finished points stay cached: rerun with ``--resume``). Thin: parses,
calls :func:`fltune.scale.sweep.run_sweep`, prints.
"""

from __future__ import annotations

import sys
import time

import click

from fltune.cli.common import echo_err, handle_errors, verbosity, verbosity_options


class SweepProgress:
    """Progress on stderr: a bar on a TTY, else a plain line per point (every ~5 % for big sweeps)."""

    def __init__(self, tty: bool):
        self.tty = tty
        self.counts = {"ok": 0, "refused": 0, "failed": 0}
        self.t0 = time.perf_counter()
        self.last = 0

    def __call__(self, done: int, total: int, row: dict) -> None:
        if row:
            s = row.get("status")
            if s in self.counts:
                self.counts[s] += 1
        tail = f"{self.counts['refused']} refused, {self.counts['failed']} failed, " \
               f"{time.perf_counter() - self.t0:.0f} s"
        if self.tty:
            width = 30
            filled = int(width * done / max(total, 1))
            sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} points ({tail})")
            if done >= total:
                sys.stderr.write("\n")
            sys.stderr.flush()
            return
        step = max(1, total // 20) if total > 50 else 1
        if done >= total or done - self.last >= step or not row:
            self.last = done
            echo_err(f"sweep: {done}/{total} points done ({tail})")


def _timeout_option(ctx, param, value):
    """click callback of ``--timeout``: a finite number of seconds > 0 (a usage error, exit 2)."""
    if value is None:
        return None
    from fltune.errors import InputError
    from fltune.scale.time_limit import validate_timeout
    try:
        number = float(value)
    except ValueError:
        number = value
    try:
        return validate_timeout(number, "--timeout")
    except InputError as exc:
        raise click.BadParameter(exc.detail) from None


@click.command("sweep")
@click.argument("sweep_file", metavar="SWEEP.yaml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "output", type=click.Path(dir_okay=False), default=None,
              help="RESULTS.csv (also RESULTS.json, RESULTS.png, RESULTS.parquet with pyarrow); "
                   "default SWEEP-results.csv in the working directory.")
@click.option("--scheduler", default="local", show_default=True, metavar="local|ADDRESS",
              callback=lambda c, p, v: __import__("fltune.scale.engine", fromlist=["_"]).scheduler_option(c, p, v),
              help="'local' (one local Dask worker process, or a local Dask cluster with --workers N) or "
                   "the address of a running Dask scheduler, e.g. tcp://host:8786.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Local Dask worker processes (with --scheduler local; default: one).")
@click.option("--resume", is_flag=True, help="Skip the points already in the cache.")
@click.option("--cache-dir", "cache_dir", type=click.Path(file_okay=False), default=None,
              help="Per-point cache (default RESULTS.cache/ beside the output).")
@click.option("--timeout", "timeout", metavar="SECONDS", default=None, callback=_timeout_option,
              help="Wall-time limit per point, s (overrides the sweep file's timeout_s; default by stage: "
                   "identify 600, design 1800, verify 3600 + 1 per Monte Carlo sample). A point still "
                   "running is a failed row and its worker is restarted.")
@click.option("--no-plot", "no_plot", is_flag=True, help="Do not write the PNG.")
@click.option("--json", "as_json", is_flag=True,
              help="Print the sweep's result as JSON on stdout (counts, files, failed points).")
@verbosity_options
@handle_errors
def command(sweep_file, output, scheduler, workers, resume, cache_dir, no_plot, as_json=False, timeout=None):
    """Sweep a design space: every point of the sweep file's grid (or latin hypercube) through
    identify, design or verify, one result row per point, on Dask distributed.

    Exit code 0 when every point ran (whatever its verdict), 1 when a point failed (crashed or timed
    out), 2 on a bad sweep file, 130 when interrupted (rerun with --resume).
    """
    from pathlib import Path

    from fltune.scale.engine import describe_scheduler
    from fltune.scale.results import output_paths
    from fltune.scale.sweep import point_tasks, run_sweep
    from fltune.scale.sweep_file import effective_timeout_s, load_sweep

    spec = load_sweep(sweep_file)
    if output is None:
        output = f"{Path(sweep_file).stem}-results.csv"
    paths = output_paths(output)
    cache = Path(cache_dir) if cache_dir else paths["cache"]
    n = len(point_tasks(spec))
    limit = effective_timeout_s(spec, timeout)
    echo_err(f"sweep: {n} points, stage {spec.stage}, on {describe_scheduler(scheduler, workers, n, isolated=True)}; "
             f"time limit {limit:g} s per point; cache {cache}")
    bar = SweepProgress(tty=sys.stderr.isatty()) if verbosity() >= 0 else None
    try:
        result = run_sweep(spec, output, scheduler=scheduler, workers=workers, resume=resume,
                           cache_dir=cache, plot=not no_plot, progress=bar, timeout_s=limit)
    except KeyboardInterrupt:
        echo_err(f"\nsweep: interrupted; the finished points are in {cache} (rerun with --resume)")
        sys.exit(130)
    if result.n_cached:
        echo_err(f"sweep: {result.n_cached} points taken from the cache (--resume)")
    for r in result.rows:
        if r.get("status") == "failed":
            echo_err(f"failed: point {[r.get(p) for p in spec.axis_paths]}: {r.get('reason')}")
    c = {s: result.count(s) for s in ("ok", "refused", "failed")}
    verdict = ""
    if spec.stage == "verify":
        verdict = f", {sum(1 for r in result.rows if r.get('passed'))} passed verify"
    # the results went to files: the summary goes to stdout (or the JSON result with --json)
    if as_json:
        from fltune.fileio import dump_json
        click.echo(dump_json({"points": len(result.rows), **c, "cached": result.n_cached,
                              "passed_verify": (sum(1 for r in result.rows if r.get("passed"))
                                                if spec.stage == "verify" else None),
                              "files": {k: str(p) for k, p in result.files.items()},
                              "exit_code": result.exit_code}), nl=False)
    else:
        click.echo(f"sweep: {len(result.rows)} points: {c['ok']} ok{verdict}, {c['refused']} refused, "
                   f"{c['failed']} failed")
        click.echo("results: " + ", ".join(str(p) for p in result.files.values()))
    sys.exit(result.exit_code)
