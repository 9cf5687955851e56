"""``fltune verify``: scenarios on short horizons, exit codes, JSON contract, report, Monte Carlo.

Physics assertions use references the verify code did not compute: the static gravity deflection of
the model's statics (closed form, E2), the controller's proxy-velocity bound V (eq. 6), the
ordering of speeds that a torque-limited PD must show. Budget: ~60 s (one design, short horizons).
"""

from __future__ import annotations

import base64
import io
import json
import math
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import fltune
from fltune.cli.main import main
from fltune.fileio import atomic_write_text, dump_yaml

RECIPE = Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml"
TS = "0.3"   # time scale of the short horizons


@pytest.fixture(scope="module")
def params():
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    return design_parameters(build_model(load_robot(RECIPE)), payload_points=2, circle=False)


@pytest.fixture(scope="module")
def params_file(params, tmp_path_factory):
    p = tmp_path_factory.mktemp("verify") / "params.yaml"
    atomic_write_text(p, dump_yaml(params))
    return p


def _run(args):
    return CliRunner().invoke(main, args, catch_exceptions=False)


def test_free_motion_contract_and_physics(params_file, params):
    r = _run(["verify", str(params_file), "--scenario", "free_motion", "--json", "--time-scale", TS])
    assert r.exit_code in (0, 1), r.output
    d = json.loads(r.stdout)
    assert isinstance(d["passed"], bool)
    assert all(set(c) >= {"name", "value", "limit", "passed"} for c in d["checks"])
    assert d["passed"] == all(c["passed"] for c in d["checks"])
    assert (r.exit_code == 0) == d["passed"]
    fm = d["scenarios"]["free_motion"]
    assert set(fm) == {"fl-vb-psmc", "vb-psmc-no-deflection", "vb-psmc"}
    for m in fm.values():
        for k in ("tip_error_max_m", "max_joint_velocity_rad_s", "residual_vibration_strain"):
            assert isinstance(m[k], float) and math.isfinite(m[k])
    V = params["vbpsmc"]["velocity_limit"]
    # eq. 6: the proxy velocity is bounded by V exactly, in every VB variant
    for m in fm.values():
        assert m["max_proxy_velocity_rad_s"] <= V * (1 + 1e-9)
    # without deflection compensation the settled tip sits on the static gravity deflection of the
    # model's statics: |w(L)| cos(theta) at the hold angles (closed form, independent of verify)
    w0 = abs(params["model"]["gravity"]["tip_deflection_m"])
    angles = [s["to_rad"] for s in d["scenario_definitions"]["free_motion"]["steps"]]
    expected = w0 * max(math.cos(a) for a in angles)
    assert fm["vb-psmc-no-deflection"]["tip_error_static_m"] == pytest.approx(expected, rel=0.05)
    # with the compensation the error is a small fraction of it (eq. 15)
    assert fm["fl-vb-psmc"]["tip_error_static_m"] < 0.2 * expected
    # strain feedback: less residual vibration than without it (Fig. 4b)
    assert fm["fl-vb-psmc"]["residual_vibration_strain"] < fm["vb-psmc"]["residual_vibration_strain"]


def test_collision_contract_and_ordering(params_file):
    r = _run(["verify", str(params_file), "--scenario", "collision", "--json", "--time-scale", TS])
    assert r.exit_code in (0, 1), r.output
    co = json.loads(r.stdout)["scenarios"]["collision"]
    assert set(co) == {"fl-vb-psmc", "fl-vb-psmc-high-v", "psmc", "pd-sat"}
    for m in co.values():
        for k in ("peak_contact_force_n", "recovery_overshoot_rad", "max_recovery_velocity_rad_s"):
            assert math.isfinite(m[k])
        assert m["torque_limit_nm"] == pytest.approx(2.0)          # paper: 2 N m for every controller
        assert m["peak_contact_force_n"] > 0                       # the obstacle is hit
    # the velocity bound: fl-vb-psmc's proxy at V, PSMC/PD-sat (no bound) faster on the same move
    assert co["fl-vb-psmc"]["max_proxy_velocity_rad_s"] <= 3.0 * (1 + 1e-9)
    assert co["psmc"]["max_approach_velocity_rad_s"] > co["fl-vb-psmc"]["max_approach_velocity_rad_s"]
    assert co["pd-sat"]["max_approach_velocity_rad_s"] > co["fl-vb-psmc"]["max_approach_velocity_rad_s"]


def test_human_push_and_report_render(params_file, tmp_path):
    rep = tmp_path / "rep"
    r = _run(["verify", str(params_file), "--scenario", "human_push", "--report", str(rep), "--time-scale", TS,
              "--seed", "4"])
    assert r.exit_code in (0, 1), r.output
    assert "paper comparison" in r.stdout      # the summary is the result: stdout
    hp = json.loads((rep / "metrics.json").read_text())["scenarios"]["human_push"]
    assert set(hp) == {"fl-vb-psmc", "pd-sat"}
    assert hp["fl-vb-psmc"]["max_displacement_rad"] > 0.5        # the large push displaces the arm far

    class P(HTMLParser):
        def __init__(self):
            super().__init__()
            self.imgs, self.tables = [], 0

        def handle_starttag(self, tag, attrs):
            a = dict(attrs)
            if tag == "img":
                self.imgs.append(a.get("src", ""))
            if tag == "table":
                self.tables += 1
    p = P()
    html = (rep / "report.html").read_text(encoding="utf-8")
    p.feed(html)
    assert "Paper comparison" in html and "Checks" in html and "Controller comparison: human_push" in html
    assert p.tables >= 3
    pngs = sorted(x.name for x in rep.glob("*.png"))
    assert len(p.imgs) == len(pngs) >= 5
    import matplotlib.image as mpimg
    for src in p.imgs:
        assert src.startswith("data:image/png;base64,")
        raw = base64.b64decode(src.split(",", 1)[1])
        assert raw[:8] == b"\x89PNG\r\n\x1a\n"
        img = mpimg.imread(io.BytesIO(raw), format="png")
        assert img.shape[0] > 100 and img.shape[1] > 100
    for name in ("human_push_joint.png", "human_push_tip.png", "human_push_strain.png",
                 "human_push_force.png", "human_push_torque.png", "human_push_proxy.png"):
        assert name in pngs


def test_exit_codes_follow_requirements(params_file):
    base = ["verify", str(params_file), "--scenario", "free_motion", "--json", "--time-scale", TS,
            "--require", "velocity_tolerance=0.5", "--require", "residual_vibration_strain=1e-3"]
    r = _run(base + ["--require", "tip_error_m=0.01"])
    d = json.loads(r.stdout)
    assert r.exit_code == 0, [c for c in d["checks"] if not c["passed"]]
    assert d["requirements"]["tip_error_m"] == {"value": 0.01, "source": "--require", "unit": "m",
                                                "nominal_only": False}
    r = _run(base + ["--require", "tip_error_m=1e-9"])
    assert r.exit_code == 1
    failed = [c["name"] for c in json.loads(r.stdout)["checks"] if not c["passed"]]
    assert failed == ["free_motion.fl-vb-psmc.tip_error_max_m"]


def test_bad_input_exit_2(tmp_path, params_file):
    r = CliRunner().invoke(main, ["verify", str(tmp_path / "missing.yaml")])
    assert r.exit_code == 2 and "Traceback" not in r.output
    bad = tmp_path / "bad.yaml"
    bad.write_text("schema: something-else\n")
    r = CliRunner().invoke(main, ["verify", str(bad)])
    assert r.exit_code == 2 and "fltune: error:" in r.stderr
    r = CliRunner().invoke(main, ["verify", str(bad), "--scenario", "nope"])
    assert r.exit_code == 2
    r = CliRunner().invoke(main, ["verify", str(params_file), "--require", "tip_error_m=-1"])
    assert r.exit_code == 2 and "requirements.tip_error_m" in r.stderr
    r = CliRunner().invoke(main, ["verify", str(params_file), "--require", "tip_eror_m=1"])
    assert r.exit_code == 2 and "did you mean 'tip_error_m'" in r.stderr


def test_monte_carlo_reproducible_and_job_independent(params, params_file):
    from fltune.stages.verify import run_verify
    from fltune.stages.verify.robustness import sample_perturbation
    from fltune.model import Model
    robot = Model.from_dict(params["model"]).robot
    assert sample_perturbation(robot, 7, 3) == sample_perturbation(robot, 7, 3)
    assert sample_perturbation(robot, 7, 3) != sample_perturbation(robot, 8, 3)
    lo, hi = robot.payload.mass_range_kg
    for i in range(20):
        s = sample_perturbation(robot, 1, i)
        assert lo <= s["payload_mass_kg"] <= hi and 0.95 <= s["youngs_factor"] <= 1.05
        assert 0.5 <= s["damping_factor"] <= 2.0 and 0.5 <= s["friction_factor"] <= 1.5
    # the CLI in this process with 1 job against the library on 2 spawned workers
    r = _run(["verify", str(params_file), "--scenario", "robustness", "--monte-carlo", "1", "--seed", "5",
              "--time-scale", "0.25", "--jobs", "1", "--json"])
    assert r.exit_code in (0, 1), r.output
    a = json.loads(r.stdout)["scenarios"]["robustness"]
    b = run_verify(params, scenarios=["robustness"], monte_carlo=1, seed=5, linear=False, time_scale=0.25,
                   jobs=2).to_dict()["scenarios"]["robustness"]
    from fltune.fileio import dump_json
    b = json.loads(dump_json(b))          # the same plain-JSON conversion as --json
    # corners: the nominal point and each uncertain quantity at each end of its range, one at a time
    # (payload 0 and 0.05 kg and the 8 other quantities of the recipe's uncertainty section), plus the
    # one Monte Carlo sample
    assert a["n_samples"] == 1 + (1 + len({lo, hi} - {robot.payload.mass_kg}) + 2 * 8)
    assert json.dumps(a, sort_keys=True, default=str) == json.dumps(b, sort_keys=True, default=str)


def test_linear_analysis_matches_simulated_ring_down(params):
    """The first flexible mode of verify's discrete linear analysis (K_s = 0) against a damped-sine fit of
    the nonlinear simulation's strain ring-down after a small step (no Coulomb friction, no encoder
    quantisation: the two nonlinearities the linear model leaves out)."""
    import dataclasses
    from scipy.optimize import curve_fit
    from fltune.control import make_controller
    from fltune.model import Model, build_model
    from fltune.params import ControllerParams
    from fltune.sim import Scenario, SensorOptions, simulate
    from fltune.stages.verify.linear_checks import loop_analysis
    from fltune.stages.verify.scenarios import SmoothSteps
    model = Model.from_dict(params["model"])
    r = model.robot
    smooth = build_model(dataclasses.replace(r, joint=dataclasses.replace(r.joint, coulomb_friction_nm=0.0)),
                         n_modes=len(model.basis))
    la = loop_analysis(smooth, params, margins=False)
    cp = ControllerParams.from_design_dict(params)
    # the ideal motor (no Stribeck, current loop, end stops: bench effects the linear model leaves out)
    sc = Scenario(duration_s=3.0, reference=SmoothSteps(0.0, (0.1,), (0.2,), (0.3,)),
                  sensors=SensorOptions(quantise_encoder=False), plant_effects="ideal")
    res = simulate(smooth, make_controller("vb-psmc", cp), sc)
    sel = (res.t > 1.0) & (res.t < 3.0)
    t, x = res.t[sel] - 1.0, res.strain_true[sel]

    def mdl(t, a, b, f, z, c, d):
        w = 2 * math.pi * f
        wd = w * math.sqrt(1 - z * z)
        return np.exp(-z * w * t) * (a * np.cos(wd * t) + b * np.sin(wd * t)) + c + d * t
    p, _ = curve_fit(mdl, t, x, p0=[x[0] - x[-1], 0.0, la["first_mode_open_hz"], 0.03, x[-1], 0.0],
                     maxfev=20000)
    assert p[2] == pytest.approx(la["first_mode_open_hz"], rel=5e-3)
    assert p[3] == pytest.approx(la["first_mode_damping_ratio_open"], rel=0.05)
