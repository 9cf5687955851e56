"""The Python API (``fltune.identify/design/verify/export``): light import, thin CLI over the same calls,
typed results with ``to_dict()``, figures, documented names with units.

References the API did not compute: the CLI's own output for the same input (the CLI must be a thin
shell over the same library calls), the export bytes ``fltune export`` writes, and the parameter set
``design_parameters`` gives. Budget: ~40 s (one design, one short verify).
"""

from __future__ import annotations

import inspect
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

import fltune
from fltune.cli.main import main

RECIPE = Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml"
API = ("identify", "design", "verify", "export")


def test_import_is_light_and_names_are_functions():
    code = ("import sys, fltune; heavy = [m for m in ('numpy', 'casadi', 'cvxpy', 'matplotlib', 'scipy') "
            "if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
    import fltune.stages.design, fltune.stages.export, fltune.stages.verify  # noqa: F401,E401
    for name in API:      # importing the stage packages must not rebind the API names
        f = getattr(fltune, name)
        assert inspect.isfunction(f) and f.__module__ == "fltune.api", name
    assert set(API) <= set(dir(fltune))
    with pytest.raises(AttributeError):
        fltune.no_such_name  # noqa: B018


@pytest.fixture(scope="module")
def designed():
    model = fltune.identify(RECIPE).model
    return model, fltune.design(model, payload_points=2, circle=False)


def test_identify_is_what_the_cli_prints():
    r = CliRunner().invoke(main, ["identify", str(RECIPE), "--json"], catch_exceptions=False)
    assert r.exit_code == 0
    assert json.loads(r.stdout) == json.loads(json.dumps(fltune.identify(RECIPE).to_dict()))


def test_design_result_is_the_parameter_set(designed):
    from fltune.stages.design import design_parameters
    model, d = designed
    ref = design_parameters(model, payload_points=2, circle=False)
    assert d.to_dict() == ref
    # K_s in the signal's unit is K_s (m/m) over the chain's factor (unit strain: the same number)
    sf = d.params["strain_feedback"]
    assert sf["gain_signal"] == pytest.approx(sf["gain"] / sf["signal_per_strain"], rel=1e-12)
    figs = d.figures()
    assert figs and all(hasattr(f, "savefig") for f in figs.values())
    for f in figs.values():
        assert any(ax.get_xlabel() for ax in f.axes)
    import matplotlib.pyplot as plt
    plt.close("all")


def test_verify_and_export_accept_the_design_result(designed, tmp_path):
    from fltune.fileio import atomic_write_text, dump_yaml
    _, d = designed
    v = fltune.verify(d, scenarios=["free_motion"], time_scale=0.3, monte_carlo=0)
    data = v.to_dict()
    assert data["passed"] == v.passed == all(c.passed for c in v.checks)
    assert all(c.kind in ("simulation", "linear", "certificate", "restated") for c in v.checks)
    pf = tmp_path / "params.yaml"
    atomic_write_text(pf, dump_yaml(d.params))
    e = fltune.export(pf, "yaml")
    r = CliRunner().invoke(main, ["export", str(pf), "--format", "yaml"], catch_exceptions=False)
    assert r.exit_code == 0
    assert e.files["fltune_params.yaml"] == r.stdout       # the CLI is a thin shell over the same call
    assert e.verification["passed"] is False                # no record: unverified
    from fltune.errors import InputError
    bad = tmp_path / "record.json"
    bad.write_text("{}")
    with pytest.raises(InputError):
        fltune.export(pf, "c", verified_by=bad)


UNIT = re.compile(r"\b(Hz|rad|rad/s|N m|kg|m/m|m\^2|kg m\^2|s|m|V|SI)\b")


@pytest.mark.parametrize("name", sorted(set(API) | {"IdentifyResult", "ExportResult"}))
def test_every_public_name_has_a_numpydoc_docstring_with_units(name):
    obj = getattr(fltune.api, name)
    doc = inspect.getdoc(obj) or ""
    assert len(doc) > 80, name
    if inspect.isfunction(obj):
        assert "Parameters" in doc and "Returns" in doc, name
    assert UNIT.search(doc), f"{name}: no unit in the docstring"
