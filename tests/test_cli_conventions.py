"""One set of CLI conventions (issue 17, docs/contracts.md "CLI conventions"): result on stdout, progress
and diagnostics on stderr (-q silences them), progress as steps and counts on a TTY and off it, yes/no
booleans, n/a claims, joined paths, option-named exit 2 for absurd values, design validates its set.

Budget: ~25 s (one quick design, two short free-motion verifies).
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from fltune.cli.main import main

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "recipes" / "paper-al-beam.yaml"


def _cli(args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def params_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("conv") / "p.yaml"
    r = _cli(["design", PAPER, "--payload-points", "1", "--no-circle", "-o", p])
    assert r.exit_code == 0, r.output
    return p


# --------------------------------------------------------------------------------------- progress
class _Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_plain_progress_is_rate_bounded_with_start_and_end():
    """Off a TTY: the start line, at most one line per 2 s of the count, and the end line."""
    from fltune.cli.progress import PLAIN_INTERVAL_S, StepProgress
    clock, out = _Clock(), io.StringIO()
    p = StepProgress("tune", stream=out, tty=False, clock=clock)
    with p.step("verify"):
        p(total=100)
        for _ in range(100):
            clock.t += 0.1           # 10 s of simulations, 100 of them
            p(1, "free_motion/fl-vb-psmc")
    lines = out.getvalue().splitlines()
    count = [ln for ln in lines if "simulations" in ln]
    assert count[0] == "tune: 0/100 simulations started" and count[-1].startswith("tune: 100/100 simulations done")
    # 10 s at one line per 2 s: 5 intermediate lines at most, plus start and end
    assert 2 <= len(count) <= 2 + math.ceil(10.0 / PLAIN_INTERVAL_S)
    assert lines[0] == "tune: verify ..." and lines[-1] == "tune: verify done (10.0 s)"
    assert p.timings["verify"] == pytest.approx(10.0)


def test_tty_progress_is_clicks_bar_and_plain_lines_are_absent():
    from fltune.cli.progress import StepProgress
    out = _Tty()
    p = StepProgress("verify", stream=out, clock=_Clock())
    assert p.tty
    p(total=5)
    for _ in range(5):
        p(1, "x")
    text = out.getvalue()
    assert "5/5" in text and "#" in text          # click's bar with its position
    assert "simulations started" not in text and text.endswith("\n")


def test_disabled_progress_prints_nothing():
    from fltune.cli.progress import StepProgress
    out = io.StringIO()
    p = StepProgress("tune", enabled=False, stream=out)
    with p.step("design"):
        p(total=3)
        p(1)
    assert out.getvalue() == "" and p.done == 1 and "design" in p.timings


# ------------------------------------------------------------------------------ verify conventions
def test_verify_summary_on_stdout_progress_on_stderr(params_file, tmp_path):
    rep = str(tmp_path / "rep") + "/"        # a trailing slash: the printed path has no '//'
    r = _cli(["verify", params_file, "--scenario", "free_motion", "--time-scale", "0.25",
              "--out-dir", rep])
    assert r.exit_code in (0, 1), r.output
    assert "verify: 0/" in r.stderr and "simulations done" in r.stderr   # CliRunner is not a TTY
    assert "verify: checks and scenarios ..." in r.stderr and "verify: checks and scenarios done (" in r.stderr
    assert r.stdout.splitlines()[-1].startswith("report: ")
    assert "//" not in r.stdout and (tmp_path / "rep" / "report.html").is_file()
    verdict = [ln for ln in r.stdout.splitlines() if ln.startswith("verify: ")]
    assert len(verdict) == 1 and "independent checks" in verdict[0]
    assert "True" not in r.stdout and "False" not in r.stdout
    stable = [ln for ln in r.stdout.splitlines() if ln.startswith("linear.stable ")]
    assert stable and " yes " in stable[0]                  # a boolean check prints yes/no
    assert "not run" in r.stdout                           # claims of scenarios that did not run


def test_verify_quiet_json_and_output_file(params_file, tmp_path):
    out = tmp_path / "result.json"
    r = _cli(["verify", params_file, "--scenario", "free_motion", "--time-scale", "0.25", "--json",
              "-q", "-o", out])
    assert r.exit_code in (0, 1), r.output
    assert r.stderr == ""                                  # -q: no progress, no warnings
    data = json.loads(r.stdout)                            # --json: JSON only on stdout
    assert data == json.loads(out.read_text()) and data["passed"] == (r.exit_code == 0)


def test_claim_not_applicable_prints_na():
    from fltune.cli.verify import claim_tag
    assert claim_tag({"reappeared": None, "applicable": False}) == "n/a"
    assert claim_tag({"reappeared": None, "applicable": None}) == "not run"
    assert claim_tag({"reappeared": True, "applicable": True}) == "yes"
    assert claim_tag({"reappeared": False, "applicable": True}) == "NO"


def test_yes_no():
    from fltune.cli.common import yes_no
    assert (yes_no(True), yes_no(False), yes_no(None), yes_no(0.0)) == ("yes", "no", "n/a", "no")


def test_one_monte_carlo_default_for_verify_and_tune():
    from fltune.cli.common import MONTE_CARLO_DEFAULT
    from fltune.cli.tune import command as tune
    from fltune.cli.verify import command as verify
    defaults = {c.name: {p.name: p.default for p in c.params} for c in (tune, verify)}
    assert defaults["tune"]["monte_carlo"] == defaults["verify"]["monte_carlo"] == MONTE_CARLO_DEFAULT > 0


# ------------------------------------------------------------------------- design and simulate
def test_design_output_file_puts_summary_on_stdout_and_warnings_on_stderr(tmp_path):
    out = tmp_path / "p.yaml"
    r = _cli(["design", PAPER, "--payload-points", "1", "--no-circle", "-o", out])
    assert r.exit_code == 0, r.output
    assert "band-pass" in r.stdout and "warning" not in r.stdout
    assert "controller.strain_gain K_s = 3500" in r.stderr
    assert yaml.safe_load(out.read_text())["schema"] == "fltune-params/1"


def test_design_refuses_a_set_it_cannot_validate(tmp_path, monkeypatch):
    """design validates its own output (fltune.params.validate_params): a set with all joint gains
    zero is exit 2 with the reason, and no file is written."""
    import fltune.stages.design as D
    real = D.design

    def zero_gains(*a, **k):
        res = real(*a, **k)
        res.params["vbpsmc"].update(kp=0.0, ki=0.0, kd=0.0)
        return res
    monkeypatch.setattr(D, "design", zero_gains)
    out = tmp_path / "p.yaml"
    r = _cli(["design", PAPER, "--payload-points", "1", "--no-circle", "-o", out])
    assert r.exit_code == 2, r.output
    err = [ln for ln in r.stderr.splitlines() if ln.startswith("fltune: error:")]
    assert len(err) == 1 and "kp" in err[0] and "Traceback" not in r.output
    assert not out.exists()


@pytest.mark.parametrize("option,value", [("--snr-db", "1e300"), ("--snr-db", "-1e300"),
                                          ("--offset", "1e300"), ("--drift", "-1e200"),
                                          ("--t-event", "1e300")])
def test_simulate_absurd_values_are_option_named_exit_2(tmp_path, option, value):
    out = tmp_path / "log.csv"
    r = _cli(["simulate", PAPER, "--log", "strain", option, value, "-o", out])
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"fltune: error: {option}:"), lines
    assert "overflowed" not in lines[0] and not out.exists()


def test_simulate_snr_inside_its_range_runs(tmp_path):
    out = tmp_path / "log.csv"
    r = _cli(["simulate", PAPER, "--log", "strain", "--snr-db", "200", "-o", out, "--json"])
    assert r.exit_code == 0, r.output
    info = json.loads(r.stdout)
    assert info["output"] == str(out) and info["rows"] == len(out.read_text().splitlines()) - 1
