"""The design's joint-speed prediction: the PID coupling's velocity overshoot over the proxy's V.

Checked against an independent time integration (scipy solve_ivp of the rigid joint driven by the
coupling PID while the proxy moves at constant speed V) and against the first-order limit.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fltune.stages.design import coupling_velocity_peak_ratio


def _peak_speed_by_ode(J, b, kp, ki, kd, V=1.0, t_end=6.0):
    # state: theta, theta_dot, integral of (theta_p - theta); proxy theta_p = V t, theta_p' = V
    def f(t, x):
        th, om, a = x
        e = V * t - th
        tau = kp * e + ki * a + kd * (V - om)
        return [om, (tau - b * om) / J, e]

    sol = solve_ivp(f, (0.0, t_end), [0.0, 0.0, 0.0], max_step=1e-3, rtol=1e-10, atol=1e-12)
    return float(np.max(sol.y[1])) / V


@pytest.mark.parametrize("J, b, kp, ki, kd", [
    (0.10864, 0.05, 150.0, 15.0, 6.5),   # the paper recipe
    (0.02, 0.0, 150.0, 15.0, 6.5),       # light joint: the zero nearly cancels a pole
    (1.0, 0.1, 4.0, 0.0, 0.8),           # plain PD, underdamped
])
def test_peak_ratio_matches_time_integration(J, b, kp, ki, kd):
    assert coupling_velocity_peak_ratio(J, b, kp, ki, kd) == pytest.approx(
        _peak_speed_by_ode(J, b, kp, ki, kd), rel=2e-3)


def test_paper_recipe_joint_overshoots_v():
    # the recipe's reflected rotor inertia makes the coupling underdamped: a real overshoot over V
    assert coupling_velocity_peak_ratio(0.10864, 0.05, 150.0, 15.0, 6.5) > 1.1


def test_pure_damper_coupling_has_no_overshoot():
    assert coupling_velocity_peak_ratio(1.0, 0.0, 0.0, 0.0, 2.0) == pytest.approx(1.0, abs=1e-3)


# --- recovery deceleration budget: the estimate against the exact PSMC on a rigid joint ---------

from fltune.control import make_controller  # noqa: E402
from fltune.stages.design import recovery_deceleration_budget  # noqa: E402
from fltune.params import ControllerParams  # noqa: E402


def _psmc_recovery_overshoot(J, F, H, V, error=2.0, t_end=6.0, fs=1000.0, sub=20):
    """Overshoot (rad) of the exact discrete PSMC/VB-PSMC recovering a rigid joint from ``error``."""
    p = ControllerParams(fs, kp=J * 400.0, ki=0.0, kd=J * 28.0, torque_limit_nm=F,
                         velocity_limit_rad_s=V, time_constant_s=H)
    ctrl = make_controller("vb-psmc" if np.isfinite(V) else "psmc", p)
    th, om = -error, 0.0
    ctrl.reset(th)
    h = 1.0 / fs / sub
    worst = 0.0
    for _ in range(int(t_end * fs)):
        tau = ctrl.step(0.0, th, 0.0)
        for _ in range(sub):
            om += h * tau / J
            th += h * om
        worst = max(worst, th)
    return worst


@pytest.mark.parametrize("V, H", [(float("inf"), 0.6), (3.0, 0.3)])
def test_budget_met_gives_overdamped_recovery(V, H):
    J, F = 0.05, 2.0
    need, have, _ = recovery_deceleration_budget(V, H, F, 0.0, J, 2.0)
    assert need < have
    assert _psmc_recovery_overshoot(J, F, H, V) < 1e-3


@pytest.mark.parametrize("V, H", [(float("inf"), 0.05), (10.0, 0.05)])
def test_budget_exceeded_gives_overshoot(V, H):
    J, F = 0.05, 2.0
    need, have, h_min = recovery_deceleration_budget(V, H, F, 0.0, J, 2.0)
    assert need > 2 * have and h_min > H
    assert _psmc_recovery_overshoot(J, F, H, V) > 0.05


def test_design_reports_the_v_that_bounds_the_joint_speed():
    from pathlib import Path

    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot

    robot = load_robot(Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml")
    p = design_parameters(build_model(robot), circle=False, payload_points=1)
    ratio = p["checks"]["joint_speed_peak_ratio_rigid"]
    J = p["model"]["rigid"]["inertia_kg_m2"]
    b = robot.joint.viscous_friction_nm_s_rad
    assert ratio == pytest.approx(_peak_speed_by_ode(J, b, 150.0, 15.0, 6.5), rel=2e-3)
    assert p["checks"]["velocity_limit_for_joint_bound_rad_s"] == pytest.approx(3.0 / ratio)
    assert any("overshoots the proxy's velocity" in w for w in p["warnings"])
