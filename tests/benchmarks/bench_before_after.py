"""Benchmark: the command-level figures of issue 16, a base revision beside this tree, interleaved.

For each of ``FLTUNE_BENCH_ROUNDS`` rounds (default 3), alternating the base tree and this tree, each in
a fresh interpreter started from a temporary directory:

- ``import numpy, scipy, scipy.signal, scipy.optimize, control, casadi, cvxpy`` (the libraries' imports);
- ``fltune design`` and ``fltune design --pid auto`` on the paper recipe (wall and user+sys CPU);
- ``fltune tune`` on the paper recipe (wall, CPU of the process and its children, and the stage times
  tune prints);
- Monte Carlo throughput: ``run_verify(params, scenarios=["robustness"], monte_carlo=100, linear=False)``
  after a warm-up run, samples (incl. the 19 payload corners) per second of wall time, and the marginal
  rate of the 100 Monte Carlo samples with the corners' fixed cost taken out.

The base revision is ``FLTUNE_BENCH_BASE`` (default ``42d1c09``, main at the start of session 3),
unpacked with ``git archive``. Medians are printed beside every round. Absolute times depend on the
machine's load (printed): the ratio of interleaved runs is the evidence. Run:
``python -m pytest tests/benchmarks/bench_before_after.py -s`` (about 4 min on an idle 2-core machine).
"""

from __future__ import annotations

import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BASE = os.environ.get("FLTUNE_BENCH_BASE", "42d1c09")
ROUNDS = int(os.environ.get("FLTUNE_BENCH_ROUNDS", "3"))

_MC = r"""
import time
from pathlib import Path
import fltune
from fltune.stages.design import design_parameters
from fltune.model import build_model
from fltune.robot import load_robot
from fltune.stages.verify import run_verify
R = Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml"
p = design_parameters(build_model(load_robot(R)))
run_verify(p, scenarios=["robustness"], monte_carlo=4, linear=False)
out = []
for n in (0, 100):
    t = time.perf_counter()
    r = run_verify(p, scenarios=["robustness"], monte_carlo=n, linear=False)
    out.append((r.scenarios["robustness"]["n_samples"], time.perf_counter() - t))
(n0, w0), (n1, w1) = out
print(f"MC {n1} {w1:.4f} {(n1 - n0) / (w1 - w0):.4f}")
"""


def _run(tree: Path, args: list[str], cwd: Path) -> tuple[float, float, str]:
    """(wall s, CPU s of the process and its children, stdout + stderr) of ``python args`` on ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    r0 = os.times()
    t = time.perf_counter()
    p = subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True,
                       timeout=900)
    wall = time.perf_counter() - t
    r1 = os.times()
    cpu = (r1.children_user - r0.children_user) + (r1.children_system - r0.children_system)
    return wall, cpu, p.stdout + p.stderr


def _base_tree(tmp: Path) -> Path | None:
    if shutil.which("git") is None:
        return None
    arch = subprocess.run(["git", "-C", str(ROOT), "archive", BASE, "fltune", "recipes"],
                          capture_output=True)
    if arch.returncode != 0:
        return None
    dest = tmp / "base"
    dest.mkdir()
    subprocess.run(["tar", "-x", "-C", str(dest)], input=arch.stdout, check=True)
    return dest


def _one_round(tree: Path, tmp: Path) -> dict:
    recipe = str(tree / "recipes" / "paper-al-beam.yaml")     # fltune/recipes links here
    row = {}
    row["imports"] = _run(tree, ["-c", "import numpy, scipy, scipy.signal, scipy.optimize, control, "
                                       "casadi, cvxpy"], tmp)[:2]
    row["design"] = _run(tree, ["-m", "fltune.cli.main", "design", recipe, "-q", "-o",
                                str(tmp / "p.yaml")], tmp)[:2]
    row["design --pid auto"] = _run(tree, ["-m", "fltune.cli.main", "design", recipe, "-q", "--pid", "auto",
                                           "-o", str(tmp / "pa.yaml")], tmp)[:2]
    shutil.rmtree(tmp / "tune", ignore_errors=True)
    w, c, out = _run(tree, ["-m", "fltune.cli.main", "tune", recipe, "--out-dir", str(tmp / "tune")], tmp)
    row["tune"] = (w, c)
    stages = [ln.strip() for ln in out.splitlines() if ln.strip().startswith("time ")]
    row["tune stages"] = re.sub(r"^time\s+", "", stages[-1]) if stages else "?"
    _, _, out = _run(tree, ["-c", _MC], tmp)
    m = re.search(r"^MC (\d+) ([\d.]+) ([\d.]+)$", out, re.M)
    row["mc"] = (int(m.group(1)) / float(m.group(2)), float(m.group(3))) if m else (float("nan"),) * 2
    return row


def test_bench_before_after():
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        base = _base_tree(tmp)
        if base is None:
            pytest.skip(f"cannot unpack {BASE} with git archive")
        trees = {"base": base, "this tree": ROOT}
        rounds: dict[str, list[dict]] = {k: [] for k in trees}
        for _ in range(ROUNDS):
            for name, tree in trees.items():
                rounds[name].append(_one_round(tree, tmp))
        load = os.getloadavg()[0]
    print(f"\nbase {BASE} beside this tree, {ROUNDS} interleaved rounds, fresh interpreters; "
          f"load average (1 min) after the runs {load:.1f}")
    med = {}
    for name in trees:
        rs = rounds[name]
        med[name] = {}
        for key in ("imports", "design", "design --pid auto", "tune"):
            walls = [r[key][0] for r in rs]
            cpus = [r[key][1] for r in rs]
            med[name][key] = statistics.median(walls)
            print(f"  {name:9s} {key:18s} wall " + " / ".join(f"{w:6.2f}" for w in walls)
                  + f" s (median {statistics.median(walls):.2f} s); CPU incl. children "
                  + f"{statistics.median(cpus):.2f} s")
        rates = [r["mc"][0] for r in rs]
        marg = [r["mc"][1] for r in rs]
        med[name]["mc"] = statistics.median(rates)
        print(f"  {name:9s} Monte Carlo N=100 (+19 corners): " + " / ".join(f"{v:5.1f}" for v in rates)
              + f" samples/s (median {statistics.median(rates):.1f}); marginal "
              + f"{statistics.median(marg):.1f} samples/s")
        print(f"  {name:9s} tune stages (last round): {rs[-1]['tune stages']}")
    for name in trees:
        m = med[name]
        print(f"  {name:9s} design / imports (wall medians): x{m['design'] / m['imports']:.2f}; "
              f"--pid auto x{m['design --pid auto'] / m['imports']:.2f}")
    b, a = med["base"], med["this tree"]
    print(f"  speed-up this tree over base: design x{b['design'] / a['design']:.2f}, tune "
          f"x{b['tune'] / a['tune']:.2f}, Monte Carlo x{a['mc'] / b['mc']:.2f}")
    print("  targets (issue 16): design <= 2x imports; tune <= 8 s warm; >= 60 Monte Carlo samples/s")
