"""fltune.stages.verify.metrics / checks / requirements against closed-form answers on synthetic signals.

Budget: < 2 s.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import fltune
from fltune.errors import InputError
from fltune.stages.verify import metrics as M
from fltune.stages.verify.checks import all_passed, check_max, check_min, check_true
from fltune.stages.verify.requirements import REQUIREMENT_KEYS, resolve_requirements

DT = 1e-3


def second_order_step(t, zeta, wn):
    wd = wn * math.sqrt(1 - zeta ** 2)
    return 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * t))


def test_first_order_step_overshoot_and_settling():
    tau = 0.2
    t = np.arange(0, 3, DT)
    y = 1 - np.exp(-t / tau)
    assert M.step_overshoot(y, 0.0, 1.0) == 0.0
    # settling into a 2 % band: tau ln 50
    assert M.settling_time(t, y, 1.0, 0.02) == pytest.approx(tau * math.log(50.0), abs=2 * DT)
    assert M.count_oscillations(y - 1.0, 0.001) == 0


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.6])
def test_second_order_overshoot_matches_closed_form(zeta):
    wn = 20.0
    t = np.arange(0, 5, DT)
    y = 3.0 * second_order_step(t, zeta, wn)        # a step of 3 from 0
    expected = 3.0 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
    assert M.step_overshoot(y, 0.0, 3.0) == pytest.approx(expected, rel=1e-4)
    # downward step: overshoot is measured in the step's direction
    assert M.step_overshoot(-y, 0.0, -3.0) == pytest.approx(expected, rel=1e-4)


def test_oscillation_count_underdamped():
    # error e = exp(-sigma t) cos(wd t): crossings while the envelope exceeds the band
    sigma, wd, band = 1.0, 2 * math.pi, 0.05
    t = np.arange(0, 10, DT)
    e = np.exp(-sigma * t) * np.cos(wd * t)
    n = M.count_oscillations(e, band)
    # extremes at t_k = k/2 - delta, delta = atan(sigma/wd)/wd (k >= 1), |e(t_k)| ~ exp(-sigma t_k):
    # one crossing between each pair of consecutive extremes beyond the band
    delta = math.atan(sigma / wd) / wd
    k_last = max(k for k in range(1, 40) if math.exp(-sigma * (k / 2 - delta)) * abs(math.cos(wd * (k / 2 - delta))) > band)
    assert n == k_last


def test_sine_amplitude_two_methods():
    t = np.arange(0, 4, DT)
    x = 1e-4 + 2.5e-5 * np.sin(2 * math.pi * 6.5 * t + 0.3)
    assert M.half_peak_to_peak(x) == pytest.approx(2.5e-5, rel=1e-4)
    assert M.sine_amplitude(t, x, 6.5) == pytest.approx(2.5e-5, rel=1e-9)
    mask = M.window_mask(t, 1.0, 2.0)
    assert mask.sum() == 1001
    assert M.half_peak_to_peak(x, np.zeros_like(x, dtype=bool)) != M.half_peak_to_peak(x, np.zeros_like(x, dtype=bool))


def test_tip_ray_error_arc_and_perpendicular():
    r, th, d = 0.5, 0.7, 0.004
    x, y = r * np.cos(th + d), r * np.sin(th + d)
    e = M.tip_ray_error([x], [y], [th])[0]
    assert e == pytest.approx(r * d, rel=1e-12)
    perp = -x * math.sin(th) + y * math.cos(th)      # distance to the ray's line
    assert e == pytest.approx(perp, rel=1e-5)
    # wrap-around at +-pi: tip just below -pi, command just above +pi - tiny
    e2 = M.tip_ray_error([math.cos(-math.pi + 0.001)], [math.sin(-math.pi + 0.001)], [math.pi - 0.001])[0]
    assert e2 == pytest.approx(0.002, rel=1e-9)


def test_recovery_exponential_and_underdamped():
    H, e0, tr = 0.1, 1.2, 1.0
    t = np.arange(0, 4, DT)
    theta = np.where(t < tr, 0.0, e0 * (1 - np.exp(-(t - tr) / H)))
    theta_dot = np.where(t < tr, 0.0, e0 / H * np.exp(-(t - tr) / H))
    r = M.recovery_metrics(t, theta, theta_dot, e0, tr, 0.005)
    assert r["overshoot_rad"] == pytest.approx(0.0, abs=1e-12)
    assert r["max_velocity_rad_s"] == pytest.approx(e0 / H, rel=1e-12)
    assert r["oscillations"] == 0
    assert r["initial_error_rad"] == pytest.approx(e0)
    assert r["settling_time_s"] == pytest.approx(H * math.log(e0 / 0.005), abs=2 * DT)
    zeta, wn = 0.2, 15.0
    y = np.where(t < tr, 0.0, e0 * second_order_step(np.maximum(t - tr, 0), zeta, wn))
    r2 = M.recovery_metrics(t, y, np.gradient(y, t), e0, tr, 0.005)
    assert r2["overshoot_rad"] == pytest.approx(e0 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)),
                                                rel=1e-4)
    assert r2["oscillations"] >= 3


def test_recovery_starts_at_turning_point():
    # released at t=1 while still moving away: error grows to 2 then decays monotonically
    t = np.arange(0, 5, DT)
    th = np.where(t < 1.5, 2.0 * np.sin(np.pi * np.clip(t - 0.5, 0, 1) / 2), 2.0 * np.exp(-(t - 1.5) / 0.2))
    r = M.recovery_metrics(t, th, np.gradient(th, t), 0.0, 1.0, 0.01)
    assert r["start_s"] == pytest.approx(1.5, abs=DT)
    assert r["initial_error_rad"] == pytest.approx(-2.0, abs=1e-6)
    assert r["overshoot_rad"] == 0.0


def test_contact_metrics_triangle():
    t = np.arange(0, 2, DT)
    f = np.clip(10.0 * (1 - np.abs(t - 1.0) / 0.5), 0, None)   # triangle, base 1 s, peak 10 N
    c = M.contact_metrics(t, f)
    assert c["peak_n"] == pytest.approx(10.0, rel=1e-3)
    assert c["mean_n"] == pytest.approx(5.0, rel=1e-2)
    assert c["duration_s"] == pytest.approx(1.0, abs=3 * DT)


def test_checks():
    assert check_max("a", 1.0, 2.0).passed and not check_max("a", 3.0, 2.0).passed
    assert not check_max("a", math.nan, 2.0).passed
    assert check_min("z", math.inf, 0.1).passed and not check_min("z", math.nan, 0.1).passed
    d = check_true("ok", True).to_dict()
    assert set(d) >= {"name", "value", "limit", "passed"} and d["passed"] is True
    assert not all_passed([]) and not all_passed([check_true("x", False)])


def _recipe_robot():
    from fltune.robot import load_robot
    return load_robot(Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml")


def test_requirements_defaults_overrides_and_errors():
    import dataclasses
    robot = _recipe_robot()
    fake_mode = SimpleNamespace(strain_per_modal_coordinate=-2e-3, tip_displacement_per_modal_coordinate=0.1)
    model = SimpleNamespace(basis=(fake_mode,))
    req = resolve_requirements(dataclasses.replace(robot, requirements={}), model)
    assert req["tip_error_m"] == 0.002 and req.sources["tip_error_m"] == "default"
    # derived: strain of a first-mode vibration with tip amplitude tip_error/2
    assert req["residual_vibration_strain"] == pytest.approx(0.5 * 0.002 * 2e-3 / 0.1)
    assert req["min_damping_ratio"] == pytest.approx(0.5 * min(robot.link.damping_ratio))
    assert req["collision_high_velocity_rad_s"] == pytest.approx(robot.controller.velocity_limit_rad_s * 5 / 3)
    r2 = resolve_requirements(dataclasses.replace(robot, requirements={"tip_error_m": 0.001,
                                                                       "tip_eror_m": 1}), model)
    assert r2["tip_error_m"] == 0.001 and r2.sources["tip_error_m"] == "robot file"
    assert any("did you mean 'tip_error_m'" in w for w in r2.warnings)
    with pytest.raises(InputError, match="requirements.velocity_tolerance"):
        resolve_requirements(dataclasses.replace(robot, requirements={"velocity_tolerance": -1}), model)
    assert set(req.to_dict()) == set(REQUIREMENT_KEYS)


def test_residual_vibration_removes_quasi_static_trend():
    t = np.arange(0, 1.5, DT)
    trend = 1e-4 + 3e-5 * t - 2e-5 * t ** 2          # slow gravity-strain change of a moving joint
    x = trend + 4e-6 * np.sin(2 * math.pi * 6.5 * t)
    # the quadratic fit takes a little of a 9.75-cycle window's sine: within 10 %
    assert M.residual_vibration(t, x) == pytest.approx(4e-6, rel=0.1)
    assert M.half_peak_to_peak(x) > 2 * 4e-6          # the raw half peak-to-peak is mostly trend
    assert M.residual_vibration(t, trend) == pytest.approx(0.0, abs=1e-12)


def test_paper_comparison_criteria_flip_with_the_data():
    from fltune.stages.verify.paper import paper_comparison
    from fltune.stages.verify.requirements import Requirements
    req = Requirements({"velocity_tolerance": 0.05, "recovery_overshoot_rad": 0.0175, "tip_error_m": 0.002,
                        "residual_vibration_strain": 2e-5}, {})

    def coll(f_fl, f_pd, o_fl, n_fl):
        base = {"max_approach_velocity_rad_s": 3.0, "peak_contact_force_n": 10.0, "mean_contact_force_n": 4.0,
                "contact_impulse_n_s": 10.0,
                "contact_strain_max": 1e-3, "contact_strain_static": 1e-3, "recovery_overshoot_rad": 0.0,
                "recovery_oscillations": 0, "recovery_max_v_c_rad_s": 0.5, "recovery_saturated_fraction": 0.1}
        return {"collision": {
            "fl-vb-psmc": {**base, "peak_contact_force_n": f_fl, "contact_impulse_n_s": f_fl,
                           "recovery_overshoot_rad": o_fl,
                           "recovery_oscillations": n_fl},
            "fl-vb-psmc-high-v": base, "psmc": {**base, "max_approach_velocity_rad_s": 5.0},
            "pd-sat": {**base, "max_approach_velocity_rad_s": 5.3, "peak_contact_force_n": f_pd,
                       "recovery_overshoot_rad": 0.1, "recovery_oscillations": 3}}}
    by = lambda out, word: next(e for e in out if word in e["claim"])  # noqa: E731
    good = paper_comparison(coll(6.8, 10.0, 0.0, 0), req, 3.0)
    assert by(good, "contact force")["reappeared"] is True and "32 %" in by(good, "contact force")["paper"]
    assert by(good, "After the release")["reappeared"] is True
    assert by(good, "keeps the joint speed")["reappeared"] is True
    assert by(good, "Free motion")["reappeared"] is None           # scenario not run
    bad = paper_comparison(coll(12.0, 10.0, 0.05, 2), req, 3.0)
    assert by(bad, "contact force")["reappeared"] is False and by(bad, "contact force")["explanation"]
    assert by(bad, "After the release")["reappeared"] is False and "FL-VB-PSMC" in by(bad, "After the release")["explanation"]


def test_large_push_sizing_against_an_ode_solver():
    """size_large_push (explicit Euler + bisection) against scipy's solve_ivp on the same rigid model."""
    from scipy.integrate import solve_ivp
    from fltune.stages.verify.scenarios import size_large_push
    J, F, x, target = 0.11, 7.9, 0.45, 2.5
    p0, d = size_large_push(J, F, x, target)
    assert p0 == pytest.approx(1.5 * F / x)
    t_start = d * math.asin(F / (p0 * x)) / math.pi          # the push overcomes F
    moving = lambda t, y: [y[1], (p0 * x * math.sin(math.pi * t / d) * (t <= d) - F) / J]  # noqa: E731
    stop = lambda t, y: y[1] if t > t_start + 1e-6 else 1.0  # noqa: E731
    stop.terminal, stop.direction = True, -1
    sol = solve_ivp(moving, (t_start, 10 * d), [0.0, 0.0], events=stop, rtol=1e-10, atol=1e-12, max_step=d / 200)
    assert sol.y[0, -1] == pytest.approx(target, rel=0.01)


def test_progress_bar_counts_and_stays_quiet_when_disabled(capsys):
    from fltune.cli.verify import Progress, parse_requirements
    bar = Progress(enabled=True)
    bar(total=3)
    for _ in range(3):
        bar(1, "step")
    err = capsys.readouterr().err
    assert "3/3" in err and err.endswith("\n") and "#" * 30 in err
    quiet = Progress(enabled=False)
    quiet(total=2)
    quiet(1, "x")
    assert capsys.readouterr().err == "" and quiet.done == 1
    assert parse_requirements(["tip_error_m=0.001", "max_contact_force_n=null"]) == \
        {"tip_error_m": 0.001, "max_contact_force_n": None}
    with pytest.raises(InputError):
        parse_requirements(["tip_error_m"])


def test_collision_speed_check_excludes_only_the_contact_phase():
    # approach at 2 rad/s, an impact spike of 5 rad/s while in contact, recovery back at -2.1 rad/s
    from fltune.stages.verify.evaluate import free_joint_speed
    t = np.arange(0, 6, DT)
    v = np.where(t < 1.0, 2.0 * np.clip(t / 0.5, 0, 1), 0.0)
    v = np.where((t >= 1.0) & (t < 1.02), 5.0, v)           # in contact (first contact at 1.0 s)
    v = np.where((t >= 3.0) & (t < 4.0), -2.1 * np.sin(np.pi * (t - 3.0)), v)   # released at 3.0 s
    assert free_joint_speed(t, v, 1.0, 3.0) == pytest.approx(2.1, abs=1e-5)
    assert free_joint_speed(t, v, math.nan, 3.0) == pytest.approx(5.0)          # no contact: whole run
    v2 = np.where((t >= 3.0) & (t < 3.01), 7.0, v)                               # a spike after the release counts
    assert free_joint_speed(t, v2, 1.0, 3.0) == pytest.approx(7.0)
