"""A simulation's result depends on its inputs alone, not on what the process simulated before.

The compiled and fast loops are cached per structure in the process. Their key once left out the free
plant's RK4 pieces. The paper recipe's stiff-link corner (E max) needs 12 pieces where the nominal
plant needs 10, and the first loop built served both: the robustness corners came out at a few parts
in 1e9 apart on a worker that had simulated other plants first. A Monte Carlo on a long-lived Dask
worker then differed from the in-process run.
"""

from __future__ import annotations

from pathlib import Path

import pytest

PAPER = Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml"


@pytest.fixture(scope="module")
def corner_tasks():
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.scale import engine
    from fltune.stages.design import design_parameters
    from fltune.stages.verify import run_verify
    params = design_parameters(build_model(load_robot(PAPER)), circle=False, payload_points=2,
                               sweep_points=100)
    seen = {}
    real = engine.map_ordered

    def spy(fn, items, **kw):
        seen["items"] = list(items)
        return real(fn, seen["items"], **kw)
    mp = pytest.MonkeyPatch()
    mp.setattr(engine, "map_ordered", spy)
    try:
        run_verify(params, scenarios=["robustness"], monte_carlo=0, time_scale=0.3, linear=False)
    finally:
        mp.undo()
    return seen["items"]


def _run(tasks, method):
    import dataclasses

    from fltune.stages.verify.runner import execute_task
    out = []
    for t in tasks:
        t = dataclasses.replace(t, runtime={"method": method}, keep_series=True)
        r = execute_task(t)
        out.append((r["metrics"]["method"], {k: v.tobytes() for k, v in r["series"].items()}))
    return out


@pytest.mark.parametrize("method", ["compiled", "fast"])
def test_corner_results_do_not_depend_on_the_order_they_ran_in(corner_tasks, method, monkeypatch):
    """The nominal and the stiff-link collision corners, with the loop caches emptied, in both orders:
    every recorded series bit for bit. (All the corners in forward and reverse order would not catch
    the old key: both orders happen to start with a 10-piece plant.)"""
    import fltune.sim.compiled as comp
    import fltune.sim.fast as fast
    if method == "compiled" and not comp.compiled_available():
        pytest.skip("no C compiler")
    pick = {(t.perturbation or {}).get("corner"): t for t in corner_tasks if t.scenario == "collision"}
    nominal, stiff = pick["nominal"], pick["link.youngs_modulus=max"]
    monkeypatch.setattr(comp, "_LOOPS", {})
    monkeypatch.setattr(fast, "_FUNCS", {})
    nominal_first = _run([nominal, stiff], method)
    monkeypatch.setattr(comp, "_LOOPS", {})
    monkeypatch.setattr(fast, "_FUNCS", {})
    stiff_first = _run([stiff, nominal], method)[::-1]
    assert {m for m, _ in nominal_first} == {method}
    assert nominal_first[0] == stiff_first[0]
    assert nominal_first[1] == stiff_first[1]


def test_the_two_corners_need_different_free_rk4_pieces(corner_tasks):
    """The premise of the test above: the corners share every other part of the old key."""
    from fltune.control import make_controller
    from fltune.sim.prepared import prepare
    from fltune.stages.verify.runner import _model_for, _with_overrides
    pieces = {}
    for t in corner_tasks:
        corner = (t.perturbation or {}).get("corner")
        if t.scenario == "collision" and corner in ("nominal", "link.youngs_modulus=max"):
            model, cp = _model_for(t.params, t.perturbation)
            ctrl = make_controller(t.run.controller, _with_overrides(cp, t.run.overrides))
            prep = prepare(model, ctrl, t.spec.scenario)
            pieces[corner] = (prep.plant_free.split_pieces, prep.plant.split_pieces, prep.substeps,
                              prep.substeps_free)
    assert pieces["nominal"][1:] == pieces["link.youngs_modulus=max"][1:]
    assert pieces["nominal"][0] != pieces["link.youngs_modulus=max"][0]
