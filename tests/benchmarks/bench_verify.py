"""Benchmark: full ``fltune verify`` and ``fltune tune`` wall time on the paper recipe; Monte Carlo
throughput (runs/s) with 1 and 2 jobs. Prints figures.

Run: ``python -m pytest tests/benchmarks/bench_verify.py -s``
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import fltune

RECIPE = Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml"


@pytest.fixture(scope="module")
def params_file(tmp_path_factory):
    from fltune.stages.design import design_parameters
    from fltune.fileio import atomic_write_text, dump_yaml
    from fltune.model import build_model
    from fltune.robot import load_robot
    p = tmp_path_factory.mktemp("bench") / "params.yaml"
    atomic_write_text(p, dump_yaml(design_parameters(build_model(load_robot(RECIPE)))))
    return p


def _wall(cmd) -> tuple[float, int]:
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    return time.perf_counter() - t, r.returncode


def test_bench_verify_and_tune(params_file, tmp_path):
    fl = [sys.executable, "-m", "fltune.cli.main"]
    w1, rc1 = _wall(fl + ["verify", str(params_file), "--json"])
    w2, rc2 = _wall(fl + ["verify", str(params_file), "--json", "--jobs", "2"])
    w3, rc3 = _wall(fl + ["verify", str(params_file), "--report", str(tmp_path / "rep"), "--jobs", "2"])
    wt, rct = _wall(fl + ["tune", "--out", str(tmp_path / "tune")])
    print(f"\nfltune verify (all scenarios, payload corners), 1 job : {w1:6.1f} s (exit {rc1})")
    print(f"fltune verify (all scenarios, payload corners), 2 jobs: {w2:6.1f} s (exit {rc2})")
    print(f"fltune verify --report, 2 jobs                       : {w3:6.1f} s (exit {rc3})")
    print(f"fltune tune (default: Monte Carlo 16, 1 job)          : {wt:6.1f} s (exit {rct})")
    print(f"load average (1 min) after the runs                   : {os.getloadavg()[0]:6.1f}")
    assert rc1 in (0, 1) and rc2 in (0, 1) and rc3 in (0, 1) and rct in (0, 1)


@pytest.mark.parametrize("jobs", [1, 2])
def test_bench_monte_carlo_throughput(params_file, jobs):
    from fltune.params import load_params
    from fltune.stages.verify import run_verify
    params = load_params(params_file)
    run_verify(params, scenarios=["robustness"], monte_carlo=0, linear=False)   # warm caches/imports
    n = 100
    t = time.perf_counter()
    r = run_verify(params, scenarios=["robustness"], monte_carlo=n, jobs=jobs, linear=False)
    wall = time.perf_counter() - t
    runs = r.scenarios["robustness"]["n_samples"]
    sim_s = runs * r.definitions["robustness"]["duration_s"]
    print(f"\nMonte Carlo, {jobs} job(s): {runs} runs in {wall:.1f} s = {runs / wall:.2f} runs/s "
          f"({sim_s / wall:.0f}x real time, each run {r.definitions['robustness']['duration_s']:.1f} s "
          f"simulated + model build + discrete poles)")
