"""Benchmark: the simulated figures the docs quote, recomputed by one ``fltune tune`` on the paper recipe.

Every ``kind: simulated`` entry of docs/figures.yaml (a verify result: a joint speed, an overshoot, a
tip error, a claim's percentage) is evaluated on this run's outputs and compared with the docs' text at
the docs' rounding, as tests/test_docs_figures.py does for the ``computed`` ones. The run takes a
minute or more, hence opt-in. Names the expressions may use:

- ``checks``: ``{check name: value}`` from ``verify/metrics.json`` (SI units, as verify prints them);
- ``metrics``: the whole ``verify/metrics.json``; ``summary``: ``tune-summary.json``;
- ``claim(i)``: the ``fltune_value`` of paper claim ``i`` (``metrics["paper_comparison"][i]``);
- ``sensitivity(parameter)``: that parameter's entry of ``metrics["sensitivity"]``;
- ``corner(name)``: the metrics of the robustness corner ``name`` (``"payload.mass=min"``, ...:
  ``metrics["scenarios"]["robustness"]["samples"][i]["metrics"]`` where its ``perturbation.corner`` is ``name``);
- ``auto_checks``, ``auto_metrics``: the same for ``fltune verify`` of ``fltune design --pid auto``
  (the set docs/design.md discusses beside the recipe's gains).

Run: ``python -m pytest tests/benchmarks/bench_docs_figures.py -s``
"""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
RECIPE = REPO / "recipes" / "paper-al-beam.yaml"


def _figures_module():
    spec = importlib.util.spec_from_file_location("docs_figures", REPO / "tests" / "test_docs_figures.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_simulated_figures_match_the_docs(tmp_path):
    F = _figures_module()
    out = tmp_path / "tune"
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "fltune.cli.main", "tune", str(RECIPE), "--out-dir", str(out),
                        "-q"], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    assert r.returncode in (0, 1), r.stderr
    fl = [sys.executable, "-m", "fltune.cli.main"]
    auto = tmp_path / "auto.yaml"
    subprocess.run(fl + ["design", str(RECIPE), "--pid", "auto", "-q", "-o", str(auto)], check=True,
                   capture_output=True)
    r = subprocess.run(fl + ["verify", str(auto), "--out-dir", str(tmp_path / "auto"), "-q"],
                       capture_output=True, text=True)
    assert r.returncode in (0, 1), r.stderr
    wall_all = time.perf_counter() - t0
    metrics = json.loads((out / "verify" / "metrics.json").read_text())
    auto_metrics = json.loads((tmp_path / "auto" / "metrics.json").read_text())
    summary = json.loads((out / "tune-summary.json").read_text())
    by_param = {s["parameter"]: s for s in metrics.get("sensitivity") or []}
    samples = metrics["scenarios"]["robustness"]["samples"]
    corners = {s["perturbation"]["corner"]: s["metrics"] for s in samples if s["perturbation"].get("corner")}
    names = {"checks": {c["name"]: c["value"] for c in metrics["checks"]}, "metrics": metrics,
             "auto_checks": {c["name"]: c["value"] for c in auto_metrics["checks"]},
             "auto_metrics": auto_metrics, "summary": summary, "sensitivity": by_param.__getitem__,
             "corner": corners.__getitem__, "math": math, "min": min, "max": max, "abs": abs,
             "claim": lambda i: metrics["paper_comparison"][i]["fltune_value"]}
    print(f"\nfltune tune paper-al-beam: {wall:.1f} s wall; with design + verify of --pid auto: "
          f"{wall_all:.1f} s")
    stale = []
    for e in F.entries("simulated"):
        value = float(eval(e["value"], dict(names)))
        number = F.quoted_number(e)
        ok = F.agrees(value, number)
        print(f"  {'ok   ' if ok else 'STALE'} {e['page']}: {e['text']!r} -> {value:.6g}")
        if not ok:
            stale.append(f"{e['page']} quotes {number} in {e['text']!r}; {e['value']} is now {value:.6g}")
    assert not stale, "\n".join(stale)


IMPORTS = "import numpy, scipy, scipy.signal, scipy.optimize, control, casadi, cvxpy"


def _cpu(cmd, env) -> tuple[float, float]:
    """(wall s, user+sys CPU s) of one child process."""
    import os
    import resource
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env={**os.environ, **env})
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def test_design_cpu_time():
    """CPU time (user+sys) and wall time of ``fltune design paper-al-beam.yaml --json`` in a fresh
    process, beside the bare imports, 3 interleaved rounds (docs/performance.md, "CPU time"). With
    ``FLTUNE_BASELINE_TREE=/tmp/main-tree`` (``git archive main fltune recipes | tar -x -C ...``) the
    baseline tree is interleaved with this one, so the ratio comes from the same load."""
    import os
    import statistics
    trees = [("this tree", REPO)]
    if os.environ.get("FLTUNE_BASELINE_TREE"):
        trees.insert(0, ("baseline", Path(os.environ["FLTUNE_BASELINE_TREE"])))
    rows: dict = {}
    for _ in range(3):
        for name, tree in trees:
            env = {"PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
            rows.setdefault(f"design, {name}", []).append(_cpu(
                [sys.executable, "-m", "fltune.cli.main", "design",
                 str(tree / "recipes" / "paper-al-beam.yaml"), "--json", "-q"], env))
            rows.setdefault(f"imports, {name}", []).append(_cpu([sys.executable, "-c", IMPORTS], env))
    print(f"\nfltune design paper-al-beam --json, fresh process, 3 interleaved rounds "
          f"(load average {os.getloadavg()[0]:.1f}):")
    med = {}
    for name, runs in rows.items():
        med[name] = statistics.median(c for _, c in runs)
        print(f"  {name:24s} user+sys " + "  ".join(f"{c:5.2f} s" for _, c in runs)
              + f"  median {med[name]:5.2f} s; wall median {statistics.median(w for w, _ in runs):5.2f} s")
    for name, _ in trees:
        print(f"  design / imports CPU time, {name}: {med[f'design, {name}'] / med[f'imports, {name}']:.2f}x")
