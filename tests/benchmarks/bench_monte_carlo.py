"""Benchmark: verify's Monte Carlo throughput on the paper recipe's robustness scenario.

Prints, from the same run:
- one core, in this process: samples/s with the FE cross-check rebuilt per perturbed model (the
  baseline, what every sample paid before) and without it (``build_model(fe_check=False)``);
- 2 local Dask workers on N samples (default 1000, ``FLTUNE_BENCH_MC_N``): the workers' start-up
  (cluster, imports, warm-up plugin) apart from the compute, and the compute rate against one core.

Targets (issue 15): >= 60 samples/s on one core; near-linear 2-worker scaling for N >= 1000 once the
workers have started. Run: ``python -m pytest tests/benchmarks/bench_monte_carlo.py -s``
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

import fltune

RECIPE = Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml"
N_SERIAL = int(os.environ.get("FLTUNE_BENCH_MC_SERIAL", "100"))
N_SCALE = int(os.environ.get("FLTUNE_BENCH_MC_N", "1000"))


@pytest.fixture(scope="module")
def params():
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    return design_parameters(build_model(load_robot(RECIPE)))


def _rate(params, n, jobs=1):
    from fltune.stages.verify import run_verify
    from fltune.stages.verify import runner
    runner._CACHE.clear()
    run_verify(params, scenarios=["robustness"], monte_carlo=0, linear=False)     # nominal model, imports
    t = time.perf_counter()
    r = run_verify(params, scenarios=["robustness"], monte_carlo=n, jobs=jobs, linear=False)
    wall = time.perf_counter() - t
    return r.scenarios["robustness"]["n_samples"], wall, r


def test_bench_monte_carlo(params, monkeypatch):
    import fltune.model as fm
    from fltune.scale import engine

    real = fm.build_model
    monkeypatch.setattr(fm, "build_model", lambda robot, *a, **k: real(robot, *a, **{**k, "fe_check": True}))
    n0, w0, r0 = _rate(params, N_SERIAL)
    monkeypatch.setattr(fm, "build_model", real)
    n1, w1, r1 = _rate(params, N_SERIAL)
    assert r0.scenarios["robustness"]["worst"] == r1.scenarios["robustness"]["worst"]   # same physics
    base, after = n0 / w0, n1 / w1
    print(f"\nMonte Carlo, paper recipe robustness scenario ({r1.definitions['robustness']['duration_s']:.1f} s "
          f"simulated per sample), one core, in-process:")
    print(f"  baseline (FE cross-check per perturbed model): {base:6.1f} samples/s  ({n0} in {w0:.1f} s)")
    print(f"  after    (no FE cross-check per sample)      : {after:6.1f} samples/s  ({n1} in {w1:.1f} s)"
          f"  x{after / base:.2f}")
    print(f"  target 60 samples/s: {'met' if after >= 60 else f'not met ({60 / after:.2f}x to go)'}")

    n1k, w_serial, _ = _rate(params, N_SCALE)
    n2k, w_two, _ = _rate(params, N_SCALE, jobs=2)
    st = dict(engine.LAST_STATS)
    comp = st.get("compute_s", w_two)
    print(f"\n{N_SCALE} samples ({n1k} runs incl. payload corners):")
    print(f"  1 core, in-process     : {w_serial:6.1f} s = {n1k / w_serial:6.1f} samples/s")
    print(f"  2 local Dask workers   : {w_two:6.1f} s wall; worker start-up {st.get('startup_s', float('nan')):.1f} s "
          f"(cluster + imports + warm-up, paid once), compute {comp:.1f} s = {n2k / comp:6.1f} samples/s "
          f"({st.get('n_tasks')} tasks)")
    print(f"  scaling once started   : x{(n2k / comp) / (n1k / w_serial):.2f} of one core (ideal x2.00; "
          f"{os.cpu_count()} cores on this machine, shared)")
