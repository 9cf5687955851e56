"""``fltune design`` reports its steps on stderr (docs/contracts.md, "CLI conventions", Progress).

Every step of the design pipeline (fltune.stages.design.reported.STEP_LABELS, the order of
docs/design.md) prints a start line and an end line with its wall time; ``-q`` silences them; ``-v``
describes each result; ``--json`` keeps stdout pure JSON; bad input is refused before the first step
line (one line on stderr), and a step that refuses mid-pipeline leaves the error line last.
click's CliRunner gives the command a stderr that is not a TTY: the plain-line path.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from fltune.cli.main import main
from fltune.stages.design.reported import STEP_LABELS

REPO = Path(__file__).resolve().parents[1]
CHEAP = REPO / "recipes" / "steel-strip-long.yaml"     # gravity-free: the fastest design
FAST = ["--no-circle", "--payload-points", "1"]


def _cli(args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _steps(stderr: str) -> list[tuple[str, float]]:
    """(label, seconds) of every ``design: LABEL done (T s)`` line, in order."""
    return [(m.group(1), float(m.group(2)))
            for m in re.finditer(r"^design: (.+) done \((\d+\.\d) s\)$", stderr, re.M)]


@pytest.fixture(scope="module")
def json_run():
    return _cli(["design", CHEAP, *FAST, "--json"])


def test_every_step_starts_and_ends_in_order_with_its_time(json_run):
    r = json_run
    assert r.exit_code == 0, r.output
    labels = list(STEP_LABELS.values())
    done = _steps(r.stderr)
    assert [name for name, _ in done] == labels
    # each end line follows its own start line, and no step starts before the previous one ended
    lines = r.stderr.splitlines()
    pos = 0
    for name in labels:
        start = lines.index(f"design: {name} ...", pos)
        end = lines.index(next(ln for ln in lines[start:] if ln.startswith(f"design: {name} done (")),
                          start)
        assert start < end
        pos = end
    total = re.search(r"^design: finished: (\d+) steps in (\d+\.\d) s$", r.stderr, re.M)
    assert total and int(total.group(1)) == len(labels)
    # the steps are timed inside the total (each rounded to 0.1 s)
    assert sum(t for _, t in done) <= float(total.group(2)) + 0.05 * (len(done) + 1)


def test_json_stdout_stays_pure_json(json_run):
    doc = json.loads(json_run.stdout)
    assert doc["schema"] == "fltune-params/1"
    assert "design:" not in json_run.stdout


def test_quiet_prints_no_step_lines(tmp_path):
    r = _cli(["design", CHEAP, *FAST, "-q", "-o", tmp_path / "p.yaml"])
    assert r.exit_code == 0, r.output
    assert r.stderr == ""
    assert (tmp_path / "p.yaml").exists()


def test_verbose_describes_the_results(tmp_path):
    r = _cli(["design", CHEAP, *FAST, "-v", "-o", tmp_path / "p.yaml"])
    assert r.exit_code == 0, r.output
    p = json.loads(_cli(["design", CHEAP, *FAST, "--json", "-q"]).stdout)
    # the K_s detail line is the designed gain itself (same recipe, same options)
    ks = re.search(r"^design:   K_s (\S+) \(", r.stderr, re.M)
    assert ks, r.stderr
    assert float(ks.group(1)) == pytest.approx(p["strain_feedback"]["gain"], rel=1e-3)
    assert re.search(r"^design:   centre \S+ Hz, edges \S+\.\.\S+ Hz$", r.stderr, re.M)


@pytest.mark.parametrize("args, needle", [
    (["--band-ratio", "1"], "--band-ratio"),
    (["--modes", "0"], "--modes"),
    (["-o", "/proc/fltune-design.yaml"], "--output"),
    (["--plots", "/proc/fltune-plots"], "--plots"),
])
def test_bad_input_is_one_line_before_any_step(args, needle):
    r = _cli(["design", CHEAP, *FAST, *args])
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("fltune: error: ") and needle in lines[0], lines
    assert r.stdout == ""


def test_missing_file_is_one_line():
    r = _cli(["design", REPO / "recipes" / "no-such-robot.yaml"])
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.exit_code == 2 and len(lines) == 1 and "no-such-robot.yaml" in lines[0], lines


def test_a_step_that_refuses_leaves_the_error_last(tmp_path):
    """A human band above the first mode: the band-pass step refuses (InfeasibleError, exit 2). The
    steps before it reported; the error line is the last line, alone of its kind, and names the
    option; the refusing step has no ``done`` line and no file is written."""
    out = tmp_path / "p.yaml"
    r = _cli(["design", CHEAP, *FAST, "--human-band-hz", "50", "-o", out])
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("fltune: error:")]
    assert len(errors) == 1 and lines[-1] == errors[0] and "--human-band-hz" in errors[0], lines
    assert all(ln.startswith("design: ") for ln in lines[:-1]), lines
    assert lines[-2] == "design: band-pass ..."
    assert "Traceback" not in r.output and not out.exists()
