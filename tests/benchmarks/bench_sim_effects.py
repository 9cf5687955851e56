"""Cost of the bench effects (issue 12) on the fast path: 10 s of the paper recipe, 3 modes, contact on.

Prints, from ONE run, the best-of-7 wall time (baseline and effects-off measured twice, interleaved,
best kept: the machine is shared) of the compiled fast path for

- the baseline: the code before issue 12, timed in a subprocess, when ``FLTUNE_BENCH_BASELINE_PATH``
  names a checkout of it (e.g. ``FLTUNE_BENCH_BASELINE_PATH=/work/main``);
- this code with every effect off (``plant_effects="ideal"``), which must stay within 20 % of it;
- this code with the recipe's effects on (torque-speed envelope, 1 kHz current loop, Stribeck,
  end stops), and with every effect on (+ backlash and the strain anti-alias).

Run: python -m pytest tests/benchmarks/bench_sim_effects.py -s
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RECIPE = ROOT / "recipes" / "paper-al-beam.yaml"

_TIMER = r'''
import sys, time
from fltune.control import make_controller
from fltune.model import build_model
from fltune.params import ControllerParams
from fltune.robot import load_robot
from fltune.sim import Obstacle, Scenario, SensorOptions, simulate
robot = load_robot(sys.argv[1])
model = build_model(robot, n_modes=3)
params = ControllerParams.from_robot(robot, model)
ref = lambda t: 0.0 if t < 0.5 else (1.0 if t < 7.0 else 0.0)
kw = dict(duration_s=10.0, reference=ref, name="paper-collision",
          obstacles=(Obstacle(angle_rad=0.6, position_m=0.5, t_on_s=0.0, t_off_s=4.0),))
mode = sys.argv[2]
if mode != "baseline":
    from fltune.sim.effects import PlantEffects
    kw["plant_effects"] = {"ideal": "ideal", "recipe": "robot", "all": PlantEffects.all()}[mode]
    if mode == "all":
        kw["sensors"] = SensorOptions(anti_alias_hz=300.0)
        import dataclasses
        robot = dataclasses.replace(robot, joint=dataclasses.replace(robot.joint, backlash_rad=0.005))
        model = build_model(robot, n_modes=3)
scen = Scenario(**kw)
ctrl = make_controller("fl-vb-psmc", params)
res = simulate(model, ctrl, scen, method="fast")
best = 1e9
for _ in range(7):
    t0 = time.perf_counter()
    res = simulate(model, ctrl, scen, method="fast")
    best = min(best, time.perf_counter() - t0)
print(f"{best:.6f} {res.substeps_free} {res.substeps} {abs(res.theta_dot).max():.4f}")
'''


def _time(mode: str, pythonpath: str) -> tuple[float, str]:
    env = dict(os.environ, PYTHONPATH=pythonpath, OPENBLAS_NUM_THREADS="1")
    recipe = Path(pythonpath) / "recipes" / "paper-al-beam.yaml"    # that tree's own recipe
    out = subprocess.run([sys.executable, "-c", _TIMER, str(recipe), mode], env=env, cwd="/",
                         capture_output=True, text=True, timeout=1800)
    if out.returncode != 0:
        raise RuntimeError(out.stderr[-2000:])
    t, sf, sc, vmax = out.stdout.split()
    return float(t), f"substeps {sf}/{sc}, max |theta_dot| {float(vmax):.3f} rad/s"


def test_bench_sim_effects():
    rows = []
    base = os.environ.get("FLTUNE_BENCH_BASELINE_PATH")
    best = lambda a, b: a if a[0] <= b[0] else b
    if base:
        b1, o1 = _time("baseline", base), _time("ideal", str(ROOT))
        b2, o2 = _time("baseline", base), _time("ideal", str(ROOT))
        rows.append(("baseline (before issue 12)",) + best(b1, b2))
        rows.append(("effects off (ideal)",) + best(o1, o2))
    else:
        rows.append(("effects off (ideal)",) + _time("ideal", str(ROOT)))
    for mode, label in (("recipe", "recipe effects on"), ("all", "every effect on")):
        rows.append((label,) + _time(mode, str(ROOT)))
    print()
    ref = rows[0][1]
    for label, t, info in rows:
        print(f"{label:28s}: {t * 1e3:8.1f} ms  {10.0 / t:7.1f}x real time  ({t / ref:5.2f} x first row; {info})")
    if base:
        off = rows[1][1]
        print(f"effects off vs baseline: {100 * (off / ref - 1):+.1f} % (limit +20 %)")
        assert off <= 1.2 * ref
