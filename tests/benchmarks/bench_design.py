"""Benchmark: wall time of `fltune design` on the paper recipe, nominal payload and a 5-point payload
range (run: python -m pytest tests/benchmarks/bench_design.py -s)."""

from __future__ import annotations

import time
from pathlib import Path

from click.testing import CliRunner

from fltune.cli.main import main

RECIPE = Path(__file__).resolve().parents[2] / "recipes" / "paper-al-beam.yaml"


def _run(args):
    t0 = time.perf_counter()
    res = CliRunner().invoke(main, ["design", str(RECIPE), "--json"] + args)
    dt = time.perf_counter() - t0
    assert res.exit_code == 0, res.output
    return dt


def test_bench_design_wall_time():
    _run(["--payload-points", "1", "--no-circle"])          # warm imports (control, cvxpy, scipy)
    rows = [("nominal payload", ["--payload-points", "1"]),
            ("nominal, no circle LMI", ["--payload-points", "1", "--no-circle"]),
            ("5-point payload range", ["--payload-points", "5"])]
    print()
    for name, args in rows:
        print(f"fltune design paper-al-beam, {name:24s}: {_run(args):6.2f} s wall")


def test_bench_designed_gain_in_nonlinear_simulation():
    """Residual vibration after a 0.5 rad step (nonlinear simulator, saturations, friction, gravity):
    designed FL-VB-PSMC vs the same gains without strain feedback (vb-psmc)."""
    import numpy as np
    from fltune.control import make_controller
    from fltune.stages.design import design_parameters
    from fltune.model import load_model
    from fltune.params import ControllerParams
    from fltune.sim import Scenario, simulate

    model = load_model(RECIPE)
    p = design_parameters(model, payload_points=1, circle=False)
    cp = ControllerParams.from_design_dict(p)
    sc = Scenario(duration_s=3.0, reference=lambda t: 0.5 if t >= 0.2 else 0.0)
    print()
    rms = {}
    for name in ("fl-vb-psmc", "vb-psmc"):
        res = simulate(model, make_controller(name, cp), sc)
        e = res.strain_true - np.mean(res.strain_true[-300:])
        win = (res.t > 0.6) & (res.t < 1.6)
        rms[name] = float(np.sqrt(np.mean(e[win] ** 2)))
        print(f"{name:12s} K_s = {cp.strain_gain if name == 'fl-vb-psmc' else 0.0:8.4g}: residual strain "
              f"RMS 0.6-1.6 s = {rms[name]:.3e}")
    print(f"linear design: first-mode zeta {p['strain_feedback']['damping_ratio_open']:.4f} -> "
          f"{p['strain_feedback']['damping_ratio']:.4f}; residual RMS ratio "
          f"{rms['vb-psmc'] / rms['fl-vb-psmc']:.2f}x")
    assert rms["fl-vb-psmc"] < rms["vb-psmc"]
