"""Sweep files: every bad field is exit 2 with the field named; grid and latin-hypercube points.

The latin-hypercube test checks the defining property (one sample per stratum on every axis), not
the sampler's output against itself.
"""

from __future__ import annotations

import math

import pytest
from click.testing import CliRunner

from fltune.cli.main import main
from fltune.errors import InputError
from fltune.scale.grid import grid_points, latin_hypercube_points
from fltune.scale.sweep_file import load_sweep


def _write(tmp_path, text: str, name: str = "sweep.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _head(paper_recipe) -> str:
    return f"robot: {paper_recipe}\nstage: identify\n"


BAD = [  # (axes / extra text, field named in the message)
    ("axes:\n  link.section.thicknes: [0.003]\n", "axes.link.section.thicknes"),
    ("axes:\n  payload.mas: [0.01]\n", "axes.payload.mas"),
    ("axes:\n  link.section.thickness: []\n", "axes.link.section.thickness"),
    ("axes:\n  link.section.thickness: [abc]\n", "axes.link.section.thickness[0]"),
    ("axes:\n  link.section.thickness: [0.003, {a: 1}]\n", "axes.link.section.thickness[1]"),
    ("axes:\n  link.section.thickness: [-0.001]\n", "axes.link.section.thickness[0]"),
    ("axes:\n  link.section.thickness: 0.003\n", "axes.link.section.thickness"),
    ("axes:\n  link.section.thickness: {range: [0.004, 0.003], count: 3}\n", "axes.link.section.thickness.range"),
    ("axes:\n  link.section.thickness: {range: [0.003], count: 3}\n", "axes.link.section.thickness.range"),
    ("axes:\n  link.section.thickness: {range: [0.003, 0.004], count: 0}\n", "axes.link.section.thickness.count"),
    ("axes:\n  link.section.thickness: {range: [0.003, 0.004], count: 2.5}\n", "axes.link.section.thickness.count"),
    ("axes:\n  link.section.thickness: {range: [0.003, 0.004]}\n", "axes.link.section.thickness.count"),
    ("axes:\n  link: [1]\n", "axes.link"),
    ("axes: {}\n", "axes"),
    ("axes:\n  payload.mass: [0.01]\nsampling: {method: sobol, samples: 4}\n", "sampling.method"),
    ("axes:\n  payload.mass: [0.01]\nsampling: {method: latin-hypercube, samples: 0}\n", "sampling.samples"),
    ("axes:\n  payload.mass: [0.01]\nsampling: {method: latin-hypercube, samples: 3, seed: x}\n", "sampling.seed"),
    ("axes:\n  payload.mass: [0.01]\nverify: {monte_carlo: -1}\n", "verify.monte_carlo"),
    ("axes:\n  payload.mass: [0.01]\nverify: {time_scale: 0}\n", "verify.time_scale"),
    ("axes:\n  payload.mass: [0.01]\nverify: {scenarios: [walk]}\n", "verify.scenarios"),
    ("axes:\n  payload.mass: [0.01]\ndesign: {ordr: 2}\n", "design"),
    ("axes:\n  payload.mass: [0.01]\nmodes: 0\n", "modes"),
    ("axes:\n  payload.mass: [0.01]\nplot: {axes: [joint.gear_ratio]}\n", "plot.axes"),
    ("axes:\n  payload.mass: [0.01]\naxis: {}\n", "axis"),
]


@pytest.mark.parametrize("body,fld", BAD)
def test_bad_sweep_file_exit_2_names_the_field(tmp_path, paper_recipe, body, fld):
    p = _write(tmp_path, _head(paper_recipe) + body)
    r = CliRunner().invoke(main, ["sweep", str(p), "-o", str(tmp_path / "out.csv")])
    assert r.exit_code == 2, r.output
    line = r.output.strip().splitlines()[-1]
    assert f": {fld}: " in line, line
    assert "Traceback" not in r.output
    assert not (tmp_path / "out.csv").exists()       # nothing written for a bad file


def test_bad_stage_and_missing_robot(tmp_path, paper_recipe):
    for text, fld in [(f"robot: {paper_recipe}\nstage: verfy\naxes:\n  payload.mass: [0.01]\n", "stage"),
                      ("robot: no-such-robot.yaml\naxes:\n  payload.mass: [0.01]\n", "robot"),
                      ("axes:\n  payload.mass: [0.01]\n", "robot")]:
        p = _write(tmp_path, text)
        r = CliRunner().invoke(main, ["sweep", str(p)])
        assert r.exit_code == 2 and f": {fld}: " in r.output, r.output


def test_robot_relative_to_the_sweep_file(tmp_path, paper_recipe):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "bench.yaml").write_text(paper_recipe.read_text())
    p = _write(tmp_path / "sub", "robot: bench.yaml\naxes:\n  payload.mass: [0.01]\n")
    spec = load_sweep(p)
    assert spec.robot_path.resolve() == (tmp_path / "sub" / "bench.yaml").resolve()


def test_grid_order_and_range_values(tmp_path, paper_recipe):
    p = _write(tmp_path, _head(paper_recipe) + "axes:\n  link.section.thickness: {range: [0.003, 0.0035], count: 3}\n"
                                                "  payload.mass: [0.01, 0.02]\n")
    spec = load_sweep(p)
    pts = grid_points(spec.axes)
    assert len(pts) == 6
    th = [pt["link.section.thickness"] for pt in pts]
    assert th[0] == 0.003 and th[-1] == 0.0035 and math.isclose(th[2], 0.00325)   # linspace, ends exact
    assert [pt["payload.mass"] for pt in pts] == [0.01, 0.02] * 3                  # last axis fastest


def test_latin_hypercube_one_sample_per_stratum(tmp_path, paper_recipe):
    n = 16
    p = _write(tmp_path, _head(paper_recipe) +
               f"sampling: {{method: latin-hypercube, samples: {n}, seed: 7}}\n"
               "axes:\n  link.section.thickness: {range: [0.003, 0.004]}\n"
               "  payload.mass: {range: [0.0, 0.04]}\n  joint.gear_ratio: [50, 74, 100, 120]\n")
    spec = load_sweep(p)
    pts = latin_hypercube_points(spec.axes, n, 7)
    assert len(pts) == n
    for path, (lo, hi) in [("link.section.thickness", (0.003, 0.004)), ("payload.mass", (0.0, 0.04))]:
        strata = sorted(int((pt[path] - lo) / (hi - lo) * n) for pt in pts)
        assert strata == list(range(n)), path                 # exactly one sample per 1/n stratum
    counts = [sum(pt["joint.gear_ratio"] == g for pt in pts) for g in (50, 74, 100, 120)]
    assert counts == [4, 4, 4, 4]                              # a list axis: stratified by level
    assert latin_hypercube_points(spec.axes, n, 7) == pts      # seeded: same points
    assert latin_hypercube_points(spec.axes, n, 8) != pts


def test_values_checked_against_the_robot_schema(tmp_path, paper_recipe):
    p = _write(tmp_path, _head(paper_recipe) + "axes:\n  boundary: [clamped, pinned]\n")
    with pytest.raises(InputError) as e:
        load_sweep(p)
    assert e.value.field == "axes.boundary[1]"


def test_bundled_sweep_recipe_is_valid(recipes_dir):
    spec = load_sweep(recipes_dir / "sweep-paper-section.yaml")
    assert spec.stage == "verify" and spec.robot_path.name == "paper-al-beam.yaml"
    assert len(grid_points(spec.axes)) == 4 * 3 * 2
