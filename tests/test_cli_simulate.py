"""``fltune simulate`` and ``fltune identify`` with logs, through click's CliRunner. Budget ~15 s.

The simulated logs carry their truth (--truth); identify must recover it; bad logs exit 2 with a
one-line message and no traceback, and write no output file.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from fltune.cli.main import main

REPO = Path(__file__).resolve().parents[1]
PAPER = str(REPO / "recipes" / "paper-al-beam.yaml")


def _run(args):
    runner = CliRunner()
    return runner.invoke(main, args, catch_exceptions=False)


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    r = _run(["simulate", PAPER, "--log", "strain", "--snr-db", "20", "--offset", "2e-4",
              "--drift", "1e-5", "--seed", "4", "-o", str(d / "ring.csv"),
              "--truth", str(d / "ring-truth.yaml")])
    assert r.exit_code == 0, r.output
    r = _run(["simulate", PAPER, "--log", "motor", "--duration", "6", "--seed", "2",
              "-o", str(d / "motor.csv"), "--truth", str(d / "motor-truth.yaml")])
    assert r.exit_code == 0, r.output
    return d


def test_simulate_writes_the_log_contract(logs):
    head = (logs / "ring.csv").read_text().splitlines()
    assert head[0] == "time,strain" and len(head) == 4001       # 4 s at the recipe's 1 kHz
    head = (logs / "motor.csv").read_text().splitlines()
    assert head[0] == "time,angle,torque" and len(head) == 6001
    truth = yaml.safe_load((logs / "ring-truth.yaml").read_text())["truth"]
    assert truth["snr_db"] == 20 and truth["modes"][0]["frequency_hz"] > 6.0


def test_simulate_is_deterministic(logs, tmp_path):
    r = _run(["simulate", PAPER, "--log", "strain", "--snr-db", "20", "--offset", "2e-4",
              "--drift", "1e-5", "--seed", "4", "-o", str(tmp_path / "again.csv")])
    assert r.exit_code == 0
    assert (tmp_path / "again.csv").read_bytes() == (logs / "ring.csv").read_bytes()


def test_identify_recovers_the_simulated_truth(logs, tmp_path):
    out = tmp_path / "model.yaml"
    r = _run(["identify", PAPER, "--strain-log", str(logs / "ring.csv"), "--motor-log",
              str(logs / "motor.csv"), "-o", str(out)])
    assert r.exit_code == 0, r.output
    model = yaml.safe_load(out.read_text())
    ring = yaml.safe_load((logs / "ring-truth.yaml").read_text())["truth"]["modes"]
    motor = yaml.safe_load((logs / "motor-truth.yaml").read_text())["truth"]
    m0 = model["clamped_modes"][0]
    assert m0["source"] == "measured"
    assert m0["frequency_hz"] == pytest.approx(ring[0]["frequency_hz"], rel=5e-3)
    assert m0["damping_ratio"] == pytest.approx(ring[0]["damping_ratio"], rel=0.10)
    assert model["robot"]["joint"]["viscous_friction"] == pytest.approx(
        motor["viscous_nm_s_rad"], rel=0.05)
    assert model["robot"]["joint"]["coulomb_friction"] == pytest.approx(
        motor["coulomb_nm"], rel=0.05)
    assert model["identification"]["motor_log"]["inertia"]["measured_kg_m2"] == pytest.approx(
        motor["inertia_kg_m2"], rel=0.05)


@pytest.mark.parametrize("content,words", [
    ("time,strian\n0,1\n", ["strain", "missing column"]),
    ("time,strain\n" + "".join(f"{k / 1000},{math.sin(k / 20)}\n" for k in range(50)),
     ["too short"]),
    ("time,strain\n" + "".join(f"{k / 1000},{'nan' if k == 7 else math.sin(k / 20)}\n"
                               for k in range(300)), ["line 9", "finite"]),
    ("time,strain\n" + "".join(f"{(k if k != 5 else 3) / 1000},{math.sin(k / 20)}\n"
                               for k in range(300)), ["time", "increase strictly"]),
    ("time,strain\n" + "".join(f"{k / 1000},{min(math.sin(0.04 * k), 0.7)}\n"
                               for k in range(1000)), ["clipped sensor", "maximum"]),
    ("time,strain\n" + "".join(f"{k / 1000},{float(v)!r}\n" for k, v in enumerate(
        np.random.default_rng(0).normal(1e-4, 1e-6, 1000))), ["no oscillation found"]),
], ids=["missing-column", "too-short", "nan", "non-monotonic", "clipped", "no-oscillation"])
def test_bad_strain_log_exit_2_one_line(tmp_path, content, words):
    log = tmp_path / "bad.csv"
    log.write_text(content)
    out = tmp_path / "model.yaml"
    runner = CliRunner()
    r = runner.invoke(main, ["identify", PAPER, "--strain-log", str(log), "-o", str(out)])
    assert r.exit_code == 2, r.output
    err = r.stderr if hasattr(r, "stderr") else r.output
    assert "Traceback" not in r.output
    line = [ln for ln in err.splitlines() if ln.startswith("fltune: error:")]
    assert len(line) == 1 and str(log) in line[0], err
    for w in words:
        assert w in line[0], line[0]
    assert not out.exists()


def test_simulate_bad_option_exit_2(tmp_path):
    runner = CliRunner()
    r = runner.invoke(main, ["simulate", PAPER, "--log", "motor", "--band", "5", "1",
                             "-o", str(tmp_path / "m.csv")])
    assert r.exit_code == 2
    assert "--band" in r.output
    assert not (tmp_path / "m.csv").exists()


def test_bad_motor_log_exit_2(tmp_path):
    log = tmp_path / "motor.csv"
    log.write_text("time,angle,speed\n" + "".join(f"{k / 1000},{k * 1e-3},1\n" for k in range(300)))
    out = tmp_path / "model.yaml"
    r = CliRunner().invoke(main, ["identify", PAPER, "--motor-log", str(log), "-o", str(out)])
    assert r.exit_code == 2
    assert "torque or current" in r.output and "Traceback" not in r.output
    assert not out.exists()
