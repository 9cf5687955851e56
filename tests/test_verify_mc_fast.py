"""Verify's cheaper Monte Carlo samples give the numbers of the route they replace (issue 15 item 3).

The reference is the per-sample route as it was, run in the same process: every perturbed model from
``build_model(perturbed_robot(...), fe_check=False)``, the linear analysis through python-control's
``interconnect``, and the nominal-payload second run for every sample (``nominal_payload="all"``).
"""

from __future__ import annotations

import math

import pytest

from verify_sabotage_sets import base_params

TS = 0.3
N = 3


def _legacy(monkeypatch):
    from fltune.model import build_model
    from fltune.stages.verify import linear_checks, runner
    real = linear_checks.loop_analysis
    monkeypatch.setattr(runner, "_perturbed_model",
                        lambda model, robot: build_model(robot, n_modes=len(model.basis), fe_check=False))
    monkeypatch.setattr(linear_checks, "loop_analysis",
                        lambda *a, **k: real(*a, **{**k, "interconnect": True}))


@pytest.fixture(scope="module")
def runs():
    from fltune.stages.verify import run_verify, runner
    mp = pytest.MonkeyPatch()
    try:
        runner._CACHE.clear()
        _legacy(mp)
        old = run_verify(base_params(), scenarios=["robustness"], monte_carlo=N, linear=False, time_scale=TS,
                         nominal_payload="all")
    finally:
        mp.undo()
    runner._CACHE.clear()
    new_all = run_verify(base_params(), scenarios=["robustness"], monte_carlo=N, linear=False, time_scale=TS,
                         nominal_payload="all")
    new = run_verify(base_params(), scenarios=["robustness"], monte_carlo=N, linear=False, time_scale=TS)
    return old, new_all, new


def _close(a, b, path=""):
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) or math.isinf(a):
            assert a == b or (math.isnan(a) and math.isnan(b)), path
        else:
            assert b == pytest.approx(a, rel=1e-9, abs=1e-300), path
    else:
        assert a == b, path


def test_every_sample_and_corner_metric_is_unchanged(runs):
    old, new_all, _ = runs
    ro, rn = old.scenarios["robustness"], new_all.scenarios["robustness"]
    assert len(ro["samples"]) == len(rn["samples"]) > N
    _close([s["metrics"] for s in ro["samples"]], [s["metrics"] for s in rn["samples"]])
    _close(ro["worst"], rn["worst"])
    _close(ro["corners"], rn["corners"])
    assert [(c.name, c.limit, c.passed) for c in old.checks] == [(c.name, c.limit, c.passed) for c in new_all.checks]
    for c, d in zip(old.checks, new_all.checks):
        _close(c.value, d.value, c.name)


def test_the_checks_do_not_depend_on_where_the_nominal_payload_run_is_made(runs):
    _, new_all, new = runs
    assert [(c.name, c.value, c.limit, c.passed) for c in new_all.checks] == \
        [(c.name, c.value, c.limit, c.passed) for c in new.checks]
    assert new.passed == new_all.passed


def test_nominal_payload_runs_at_the_corners_by_default(runs):
    _, new_all, new = runs
    rb, ra = new.scenarios["robustness"], new_all.scenarios["robustness"]
    assert rb["nominal_payload"] == "corners" and ra["nominal_payload"] == "all"
    for s, t in zip(rb["samples"], ra["samples"]):
        m, ma = s["metrics"], t["metrics"]
        assert m["payload_told_kg"] == pytest.approx(s["perturbation"]["payload.mass"])
        if s["perturbation"]["kind"] == "monte-carlo":
            assert "tip_error_max_m_nominal_payload" not in m
            assert "tip_error_max_m_nominal_payload" in ma
        else:
            assert m["tip_error_max_m_nominal_payload"] == ma["tip_error_max_m_nominal_payload"]
        assert {k: v for k, v in m.items() if k != "tip_error_max_m_nominal_payload"} == \
            {k: v for k, v in ma.items() if k != "tip_error_max_m_nominal_payload"}
    # the corners' worst is the worst over the corners of the "all" run
    corner_worst = max(t["metrics"]["tip_error_max_m_nominal_payload"] for t in ra["samples"]
                       if t["perturbation"]["kind"] == "corner")
    assert rb["worst"]["tip_error_max_m_nominal_payload"]["value"] == corner_worst
    assert rb["worst"]["tip_error_max_m_nominal_payload"]["sample"]["kind"] == "corner"


def test_the_report_says_where_the_nominal_payload_figure_comes_from(runs):
    from fltune.stages.verify.report import _robust_worst
    _, new_all, new = runs
    row = dict(_robust_worst(new.scenarios["robustness"])["rows"])["tip_error_max_m_nominal_payload"]
    assert "corners" in row[1] and "not run per Monte Carlo sample" in row[1]
    row = dict(_robust_worst(new_all.scenarios["robustness"])["rows"])["tip_error_max_m_nominal_payload"]
    assert "not run per Monte Carlo sample" not in row[1]


def test_bad_nominal_payload_option_is_input_error():
    from fltune.errors import InputError
    from fltune.stages.verify import run_verify
    with pytest.raises(InputError, match="nominal_payload"):
        run_verify(base_params(), scenarios=["robustness"], monte_carlo=1, linear=False, time_scale=TS,
                   nominal_payload="some")
