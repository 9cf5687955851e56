"""Benchmark: `fltune design` on the paper recipe beside the import time of its own libraries, from the
same run (run: python -m pytest tests/benchmarks/bench_design.py -s).

Issue 16 asks design (auto PID included) to take at most 2x the imports of numpy, scipy, control,
casadi and cvxpy. Each row is a fresh interpreter, the rows interleaved over rounds; CPU time
(user+sys of the child) is printed beside the wall time because the machine is shared. The old route
(python-control/scipy responses and simulations, the cvxpy SDPs, per-gain loops; kept in
tests/test_design_speed.py) is timed in-process beside the new one.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from click.testing import CliRunner

from fltune.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
RECIPE = ROOT / "recipes" / "paper-al-beam.yaml"
IMPORTS = "import numpy, scipy, control, casadi, cvxpy"


def _child(args) -> tuple[float, float]:
    """(wall s, CPU s = user + sys) of one fresh interpreter."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1")
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable] + args, env=env, cwd=tempfile.gettempdir(), check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def test_bench_design_beside_imports(tmp_path):
    out = str(tmp_path / "p.yaml")
    rows = {"imports (numpy scipy control casadi cvxpy)": ["-c", IMPORTS],
            "fltune design paper-al-beam": ["-m", "fltune.cli.main", "design", str(RECIPE), "-o", out],
            "fltune design paper-al-beam --pid auto": ["-m", "fltune.cli.main", "design", str(RECIPE),
                                                       "--pid", "auto", "-o", out]}
    _child(rows["imports (numpy scipy control casadi cvxpy)"])        # warm the file cache
    got = {k: [] for k in rows}
    for _ in range(3):
        for k, args in rows.items():
            got[k].append(_child(args))
    med = {k: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v)) for k, v in got.items()}
    imp = med["imports (numpy scipy control casadi cvxpy)"]
    print(f"\nload average {os.getloadavg()[0]:.1f}; medians of 3 interleaved rounds")
    for k, (w, c) in med.items():
        print(f"{k:44s}: {w:6.2f} s wall ({w / imp[0]:4.2f}x imports), {c:6.2f} s CPU "
              f"({c / imp[1]:4.2f}x imports)")


def test_bench_design_old_route_beside_new():
    """In-process CPU time of design_parameters, the old route and the new, interleaved (imports paid)."""
    sys.path.insert(0, str(ROOT / "tests"))
    from test_design_speed import _old_design
    from fltune.model import load_model
    from fltune.stages.design import design_parameters

    model = load_model(RECIPE)
    for pid in (None, "auto"):
        kw = {"pid": pid} if pid else {}
        _old_design(model, **kw), design_parameters(model, **kw)          # warm lazy imports
        t = {"old": [], "new": []}
        for _ in range(3):
            for name, f in (("old", _old_design), ("new", design_parameters)):
                c0 = time.process_time()
                f(model, **kw)
                t[name].append(time.process_time() - c0)
        old, new = statistics.median(t["old"]), statistics.median(t["new"])
        print(f"design_parameters (pid {pid or 'keep'}): old route {old:5.2f} s CPU, new {new:5.2f} s CPU, "
              f"{old / new:4.2f}x")


def _run(args):
    t0 = time.perf_counter()
    res = CliRunner().invoke(main, ["design", str(RECIPE), "--json"] + args)
    dt = time.perf_counter() - t0
    assert res.exit_code == 0, res.output
    return dt


def test_bench_design_wall_time():
    _run(["--payload-points", "1", "--no-circle"])          # warm imports (control, scipy, clarabel)
    rows = [("nominal payload", ["--payload-points", "1"]),
            ("nominal, no circle LMI", ["--payload-points", "1", "--no-circle"]),
            ("5-point payload range", ["--payload-points", "5"])]
    print()
    for name, args in rows:
        print(f"fltune design paper-al-beam, {name:24s}: {_run(args):6.2f} s wall (in-process, warm)")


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
