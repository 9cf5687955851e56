"""``fltune sweep`` end to end: rows against closed forms, refused/failed rows, exit codes, and
the same rows (byte for byte) in this process and on a 2-worker LocalCluster; verify's Monte Carlo
identical on 1 job and on a 2-worker cluster.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.optimize import brentq

from fltune.cli.main import main
from fltune.scale.results import read_csv_rows

CHEAP_DESIGN = "design: {circle: false, payload_points: 2, sweep_points: 100}\n"


def _sweep(tmp_path, text, *args, name="s"):
    p = tmp_path / f"{name}.yaml"
    p.write_text(text)
    out = tmp_path / f"{name}.csv"
    r = CliRunner().invoke(main, ["sweep", str(p), "-o", str(out), *args])
    return r, out


def _clamped_tip_mass_f1(L, E, rho, w, h, M):
    """First clamped-free frequency with a tip mass (beam-reference.md; tip rotary inertia neglected):
    1 + cos l cosh l + mu l (cos l sinh l - sin l cosh l) = 0, f = l^2 sqrt(EI / (rho A L^4)) / (2 pi)."""
    A, I = w * h, w * h ** 3 / 12.0
    mu = M / (rho * A * L)
    g = lambda l: 1 + math.cos(l) * math.cosh(l) + mu * l * (math.cos(l) * math.sinh(l) - math.sin(l) * math.cosh(l))
    lam = brentq(g, 0.5, 1.875104)     # below the bare-beam root 1.8751
    return lam ** 2 * math.sqrt(E * I / (rho * A * L ** 4)) / (2 * math.pi)


def test_identify_sweep_rows_match_the_closed_form(tmp_path, paper_recipe):
    th, ms = [0.003, 0.0032, 0.0035], [0.01, 0.02]
    r, out = _sweep(tmp_path, f"robot: {paper_recipe}\nstage: identify\naxes:\n"
                              f"  link.section.thickness: {th}\n  payload.mass: {ms}\n")
    assert r.exit_code == 0, r.output
    rows = read_csv_rows(out)
    header = list(rows[0])
    assert header[:2] == ["link.section.thickness", "payload.mass"]
    for col in ("status", "first_mode_hz", "strain_gain", "damping_ratio", "reason"):
        assert col in header
    expected = [(t, m) for t in th for m in ms]          # grid order: last axis fastest
    assert [(float(x["link.section.thickness"]), float(x["payload.mass"])) for x in rows] == expected
    for row, (t, m) in zip(rows, expected):
        assert row["status"] == "ok" and row["strain_gain"] == ""     # identify: no design figures
        f_ref = _clamped_tip_mass_f1(0.5, 70e9, 2700.0, 0.012, t, m)
        assert float(row["first_mode_hz"]) == pytest.approx(f_ref, rel=2e-4)   # tip inertia 1e-7 kg m^2
    # the paper bench (h = 3.2 mm, M = 20 g): 6.56 Hz (paper footnote 1: 6.5 Hz)
    assert float(rows[3]["first_mode_hz"]) == pytest.approx(6.56, abs=0.01)
    data = json.loads((tmp_path / "s.json").read_text())
    assert data["schema"] == "fltune-sweep/1" and len(data["rows"]) == 6
    assert (tmp_path / "s.png").stat().st_size > 1000


def test_refused_point_is_a_row_and_exit_0(tmp_path, paper_recipe):
    # 0.8 mm sags far beyond the small-deflection model: the robot stage refuses that point
    r, out = _sweep(tmp_path, f"robot: {paper_recipe}\nstage: identify\naxes:\n"
                              "  link.section.thickness: [0.0008, 0.0032]\n")
    assert r.exit_code == 0, r.output
    rows = read_csv_rows(out)
    assert [x["status"] for x in rows] == ["refused", "ok"]
    assert "sag" in rows[0]["reason"] and rows[0]["first_mode_hz"] == ""


def test_crashed_point_is_failed_and_exit_1(tmp_path, paper_recipe, monkeypatch):
    # points run in a worker process: the crash is injected through the test-only hook, which travels
    # inside the point's task (fltune.scale.points.TEST_FAULT_ENV)
    monkeypatch.setenv("FLTUNE_TEST_SWEEP_FAULT", "1:crash")
    r, out = _sweep(tmp_path, f"robot: {paper_recipe}\nstage: identify\naxes:\n"
                              "  link.section.thickness: [0.0032, 0.0035]\n")
    assert r.exit_code == 1, r.output
    rows = read_csv_rows(out)
    assert [x["status"] for x in rows] == ["ok", "failed"]
    assert "RuntimeError: test fault injected" in rows[1]["reason"]
    # a failed point is not cached: a resumed sweep runs it again
    assert len(list((tmp_path / "s.cache").glob("*.json"))) == 1


def test_design_sweep_local_cluster_equals_serial(tmp_path, paper_recipe):
    text = (f"robot: {paper_recipe}\nstage: design\n{CHEAP_DESIGN}"
            "axes:\n  link.section.thickness: [0.0032, 0.0035]\n  payload.mass: [0.02]\n")
    r1, out1 = _sweep(tmp_path, text, name="serial")
    r2, out2 = _sweep(tmp_path, text, "--workers", "2", name="cluster")
    assert r1.exit_code == 0 and r2.exit_code == 0, r1.output + r2.output
    assert "local Dask cluster of 2" in r2.output
    assert out1.read_text() == out2.read_text()
    rows = read_csv_rows(out1)
    for row in rows:
        # strain feedback adds damping to the first mode: closed > open (eqs. 33-35 design target)
        assert float(row["damping_ratio"]) > float(row["damping_ratio_open"]) > 0
        assert float(row["strain_gain"]) != 0


def test_monte_carlo_two_workers_equals_serial(paper_recipe):
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.stages.verify import run_verify

    params = design_parameters(build_model(load_robot(paper_recipe)), circle=False, payload_points=2,
                               sweep_points=100)
    kw = dict(scenarios=["robustness"], monte_carlo=4, seed=3, time_scale=0.2, linear=False)
    a = run_verify(params, jobs=1, **kw).to_dict()
    b = run_verify(params, jobs=2, **kw).to_dict()
    assert a["settings"].pop("jobs") == 1 and b["settings"].pop("jobs") == 2
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)   # NaN-safe equality
    samples = a["scenarios"]["robustness"]["samples"]
    rb = a["scenarios"]["robustness"]
    assert rb["n_corners"] == 1 + 2 * 9 and len(samples) == rb["n_corners"] + 4   # corners + Monte Carlo
    masses = [s["perturbation"]["payload_mass_kg"] for s in samples if s["perturbation"]["kind"] == "monte-carlo"]
    assert len(set(masses)) == 4 and all(0.0 <= m <= 0.05 for m in masses)   # drawn over mass_range


def test_cheap_perturbed_model_same_physics_without_fe(paper_recipe):
    from fltune.model import build_model
    from fltune.robot import load_robot
    robot = load_robot(paper_recipe)
    full, cheap = build_model(robot), build_model(robot, fe_check=False)
    for a, b in zip(full.basis + full.hub_modes, cheap.basis + cheap.hub_modes):
        assert a.frequency_hz == b.frequency_hz and a.participation == b.participation
        assert a.strain_per_modal_coordinate == b.strain_per_modal_coordinate
        assert a.fe_relative_difference < 1e-6 and math.isnan(b.fe_relative_difference)
    assert cheap.extra["fe_check"]["skipped"] is True and cheap.rigid == full.rigid
    assert np.allclose(cheap.gravity.table_offset_rad, full.gravity.table_offset_rad, rtol=0, atol=0)
