"""``verify --runtime c``: the exported C runtime as the controller of every scenario (issue 16, item 1).

- double, encoder quantisation off: every metric and check value of the C run equals the ordinary
  Python verify (an independent run: its fast path, CasADi mirror of the Python controllers) to 1e-9
  relative;
- quantisation on: the verdicts agree and the JSON carries the ``runtime_comparison`` block;
- float: the differences are listed;
- no C compiler: exit 2 with one line, the default runtime still runs.
"""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest
from click.testing import CliRunner

from test_export_fixtures import fixture_params

needs_cc = pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                              reason="no C compiler")
KW = dict(scenarios=["free_motion", "collision"], time_scale=0.1, linear=False)


@pytest.fixture(scope="module")
def paper_params(tmp_path_factory):
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    from conftest import RECIPES
    return design_parameters(build_model(load_robot(RECIPES / "paper-al-beam.yaml")), payload_points=2,
                             circle=False)


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FLTUNE_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "cache"))


def _leaves(tree, prefix=""):
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _leaves(v, f"{prefix}.{k}")
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _leaves(v, f"{prefix}[{i}]")
    elif isinstance(tree, (bool, int, float)):
        yield prefix, float(tree)


def _assert_leaves_close(a, b, rtol):
    la, lb = dict(_leaves(a)), dict(_leaves(b))
    assert la.keys() == lb.keys()
    assert len(la) > 100
    for k in la:
        x, y = la[k], lb[k]
        if math.isnan(x) or math.isnan(y):
            assert math.isnan(x) and math.isnan(y), k
            continue
        assert abs(x - y) <= rtol * max(abs(x), abs(y)) or x == y, (k, x, y)


@needs_cc
def test_c_runtime_controller_equals_python_step_by_step():
    """Signals of every step, including non-finite inputs (fault paths), match the Python reference."""
    from fltune.control import make_controller
    from fltune.stages.export.c_controller import c_runtime_controller
    from fltune.params import ControllerParams
    p = fixture_params()
    cp = ControllerParams.from_design_dict(p)
    rng = np.random.default_rng(3)
    for name in ("fl-vb-psmc", "pd-sat", "pid"):
        c, py = c_runtime_controller(p, name), make_controller(name, cp)
        c.reset(0.2)
        py.reset(0.2)
        for k in range(4000):
            th = 0.2 + 0.4 * math.sin(0.002 * k) + 1e-3 * rng.standard_normal()
            eps = 2e-4 * math.sin(0.07 * k)
            thd = 0.9 if k > 50 else 0.2
            if k in (700, 701):
                th = math.nan
            if k == 1200:
                eps = math.inf
            if k == 1500:
                thd = math.nan
            tc, tp = c.step(thd, th, eps), py.step(thd, th, eps)
            assert abs(tc - tp) <= 1e-12 * max(1.0, abs(tp)), (name, k, tc, tp)
            for key, v in py.signals.items():
                w = c.signals[key]
                if isinstance(v, float) and math.isnan(v):
                    assert math.isnan(w), (name, k, key)
                else:
                    assert abs(float(w) - float(v)) <= 1e-12 * max(1.0, abs(float(v))), (name, k, key, w, v)
    from fltune.errors import InputError
    with pytest.raises(InputError):
        c.reset(math.nan)


@needs_cc
def test_double_without_quantisation_equals_python_verify(paper_params):
    from fltune.stages.verify import run_verify
    py = run_verify(paper_params, quantise_encoder=False, **KW)
    c = run_verify(paper_params, runtime="c", quantise_encoder=False, **KW)
    assert c.settings["runtime"] == "c"
    _assert_leaves_close(py.scenarios, c.scenarios, 1e-9)
    assert [x.name for x in py.checks] == [x.name for x in c.checks]
    for a, b in zip(py.checks, c.checks):
        assert abs(a.value - b.value) <= 1e-9 * max(abs(a.value), abs(b.value)) or a.value == b.value, a.name
        assert a.passed == b.passed, a.name
    assert c.passed == py.passed
    block = c.runtime_comparison
    assert block["verdicts_agree"] and block["max_relative_difference"] <= 1e-9
    # the comparison is not vacuous: it covered every scenario metric and check
    assert block["n_compared"] >= len(dict(_leaves(c.scenarios))) + len(c.checks)


@needs_cc
def test_quantised_run_lists_differences_and_keeps_the_verdict(paper_params, tmp_path):
    from fltune.stages.verify import run_verify
    py = run_verify(paper_params, **KW)
    c = run_verify(paper_params, runtime="c", report_dir=tmp_path / "rep", **KW)
    assert c.passed == py.passed
    d = json.loads(json.dumps(c.to_dict(), default=float))
    block = d["runtime_comparison"]
    assert block["runtime"] == "c" and block["precision"] == "double" and block["verdicts_agree"]
    assert {x["name"] for x in block["checks"]} == {x.name for x in py.checks}
    for m in block["metrics"]:
        assert m["rel_diff"] > 0 and m["abs_diff"] == pytest.approx(abs(m["python"] - m["c"]))
    metrics = json.loads((tmp_path / "rep" / "metrics.json").read_text()) \
        if (tmp_path / "rep" / "metrics.json").exists() else None
    assert metrics is None or "runtime_comparison" in metrics
    assert "runtime comparison" in (tmp_path / "rep" / "report.html").read_text().lower()


@needs_cc
def test_float_runtime_lists_its_differences(paper_params):
    from fltune.stages.verify import run_verify
    c = run_verify(paper_params, runtime="c", precision="float", quantise_encoder=False, **KW)
    block = c.runtime_comparison
    assert block["precision"] == "float"
    assert block["n_different"] > 0 and block["metrics"]          # binary32 rounding shows
    assert 0 < block["max_relative_difference"] < 1e-2
    assert any("runtime c (float)" in w for w in c.warnings) or not block["verdicts_agree"]


def test_no_compiler_is_exit_2_with_one_line(tmp_path, monkeypatch):
    from fltune.cli.main import main as cli
    from fltune.fileio import dump_yaml
    p = tmp_path / "params.yaml"
    p.write_text(dump_yaml(fixture_params()))
    monkeypatch.setenv("CC", "")
    res = CliRunner().invoke(cli, ["verify", str(p), "--runtime", "c"])
    assert res.exit_code == 2, res.output
    err = res.stderr if hasattr(res, "stderr") else res.output
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "C compiler" in lines[0] and "--runtime" in lines[0], lines
    assert "Traceback" not in res.output
    from fltune.stages.export.c_build import find_c_compiler
    assert find_c_compiler() is None
    monkeypatch.setenv("CC", "/nonexistent/cc")
    assert find_c_compiler() is None


def test_tune_without_compiler_is_exit_2_before_anything_is_written(tmp_path, monkeypatch):
    from fltune.cli.main import main as cli
    monkeypatch.setenv("CC", "")
    out = tmp_path / "run"
    res = CliRunner().invoke(cli, ["tune", "--runtime", "c", "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert "C compiler" in res.output and "Traceback" not in res.output
    assert not (out / "params.yaml").exists() and not (out / "model.yaml").exists()


@needs_cc
def test_comparison_fails_a_runtime_that_differs(paper_params, monkeypatch):
    """The comparison can fail: a C runtime built with K_p 5 % off shows up in every scenario."""
    import fltune.stages.export.c_controller as cc
    from fltune.stages.verify import run_verify
    real = cc.c_runtime_controller

    def sabotaged(params, name, controller_params=None, precision="double"):
        return real(params, name, controller_params.replace(kp=1.05 * controller_params.kp), precision)
    monkeypatch.setattr(cc, "c_runtime_controller", sabotaged)
    c = run_verify(paper_params, runtime="c", quantise_encoder=False, **KW)
    block = c.runtime_comparison
    assert block["max_relative_difference"] > 1e-4
    paths = {m["metric"].split(".")[0] for m in block["metrics"] if m["rel_diff"] > 1e-6}
    assert {"free_motion", "collision"} <= paths
    assert any("differ from Python" in w or "differs" in w for w in c.warnings)
