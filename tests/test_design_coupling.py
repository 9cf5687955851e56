"""The design's joint-speed prediction: the PID coupling's velocity overshoot over the proxy's V.

Checked against an independent time integration (scipy solve_ivp of the rigid joint driven by the
coupling PID while the proxy moves at constant speed V) and against the first-order limit.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fltune.design import coupling_velocity_peak_ratio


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
