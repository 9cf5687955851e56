"""Auto PID (fltune.joint_gains): the predicted joint-speed overshoot against an independently
integrated rigid joint driven by a proxy moving at V, the constraints on the chosen gains, and what
design says about given gains that violate them."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _simulated_peak(J, b, kp, ki, kd, V=3.0):
    """Rigid joint J th'' + b th' = kp e + ki int e + kd e', e = th_p - th, the proxy th_p = V t from
    rest (its velocity steps to V): integrated with solve_ivp (RK45, tight tolerances), peak th'/V."""
    from scipy.integrate import solve_ivp

    def f(t, x):
        th, om, ie = x
        e = V * t - th
        tau = kp * e + ki * ie + kd * (V - om)
        return [om, (tau - b * om) / J, e]

    poles = np.roots([J, kd + b, kp, ki])
    tend = 12.0 / float(np.min(-poles.real))
    sol = solve_ivp(f, (0.0, tend), [0.0, 0.0, 0.0], rtol=1e-10, atol=1e-12, max_step=tend / 4000)
    return float(np.max(sol.y[1])) / V


@pytest.mark.parametrize("J", [0.1086, 0.06, 0.03, 0.02])
def test_auto_pid_overshoot_matches_a_simulated_rigid_joint(J):
    from fltune.joint_gains import auto_pid
    a = auto_pid(J, 0.05, 4.66, 1e-3, delay_samples=1, velocity_tolerance=0.05)
    sim = _simulated_peak(J, 0.05, a.kp, a.ki, a.kd)
    assert a.velocity_peak_ratio == pytest.approx(sim, rel=0.01)
    assert sim - 1.0 <= 0.05
    assert a.pm_deg >= 45.0 and a.gm_db >= 6.0
    assert math.sqrt(a.kp / J) / (2 * math.pi) <= 4.66 / 2 * (1 + 1e-9)


def test_paper_gains_overshoot_as_measured_in_the_issue():
    """bench-models.md: 1.174 at the paper's gains and J = 0.1086; our simulation agrees."""
    from fltune.joint_gains import coupling_velocity_peak_ratio
    r = coupling_velocity_peak_ratio(0.1086, 0.05, 150.0, 15.0, 6.5)
    assert r == pytest.approx(1.174, abs=2e-3)
    assert r == pytest.approx(_simulated_peak(0.1086, 0.05, 150.0, 15.0, 6.5), rel=0.01)


def test_margins_with_delay_against_python_control():
    """rigid_loop_margins (grid + e^{-s tau}) against python-control on a Pade-free check: the PM
    of L without delay minus w_c tau in degrees."""
    import control as ct
    from fltune.joint_gains import rigid_loop_margins
    J, b, kp, ki, kd, tau = 0.1, 0.05, 20.0, 10.0, 3.0, 1.5e-3
    L = ct.tf([kd, kp, ki], [J, b, 0.0, 0.0])
    gm, pm, _sm, wg, wc, _ws = ct.stability_margins(L)
    m = rigid_loop_margins(J, b, kp, ki, kd, tau)
    assert m["pm_deg"] == pytest.approx(pm - math.degrees(wc * tau), abs=0.2)
    assert m["crossover_hz"] == pytest.approx(wc / (2 * math.pi), rel=2e-3)


def test_infeasible_requirements_raise_with_the_reason():
    from fltune.errors import InfeasibleError
    from fltune.joint_gains import auto_pid
    with pytest.raises(InfeasibleError, match="no PID gains"):
        auto_pid(0.1, 0.05, 4.0, 0.05, delay_samples=20, velocity_tolerance=0.0)


def test_design_says_what_auto_would_choose_for_violating_gains():
    from fltune.stages.design import design_parameters
    from fltune.model import load_model
    model = load_model(ROOT / "recipes" / "paper-al-beam.yaml")
    p = design_parameters(model, payload_points=1, circle=False, sweep_points=40)
    vb = p["vbpsmc"]
    assert vb["pid_mode"] == "keep" and vb["kp"] == 150.0
    assert any(v.startswith("velocity overshoot 17.3 %") for v in vb["pid_violations"])
    w = [x for x in p["warnings"] if x.startswith("controller.pid")]
    assert len(w) == 1 and "auto would choose kp" in w[0] and "--pid auto" in w[0]
    pa = design_parameters(model, payload_points=1, circle=False, sweep_points=40, pid="auto")
    va = pa["vbpsmc"]
    assert va["pid_mode"] == "auto" and va["pid_violations"] == []
    assert (va["kp"], va["ki"], va["kd"]) == pytest.approx(
        (vb["pid_auto"]["kp"], vb["pid_auto"]["ki"], vb["pid_auto"]["kd"]))
    assert pa["checks"]["joint_speed_peak_ratio_rigid"] <= 1.05
    # the full discrete joint loop with the flexible modes and the delay keeps the margins too
    assert pa["margins"]["joint_loop"]["pm_deg"] >= 45.0 and pa["margins"]["joint_loop"]["gm_db"] >= 6.0
