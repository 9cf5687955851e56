"""Hard inputs that need a real process (issue 14): FIFOs, devices and directories as input files
(refused before any read: no hang), and SIGINT/SIGTERM (exit 130, one line, no output written).

Each case runs ``python -m fltune`` in a subprocess with a timeout, so a hang fails the test instead
of stalling the suite.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "fltune" / "recipes" / "paper-al-beam.yaml"
TIMEOUT_S = 60


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    return env


def _cmd(*args):
    return [sys.executable, "-c", "from fltune.cli.main import main; main()", *map(str, args)]


def _run(*args):
    return subprocess.run(_cmd(*args), capture_output=True, text=True, timeout=TIMEOUT_S,
                          env=_env())


def _assert_one_error(res, *needles):
    assert res.returncode == 2, (res.returncode, res.stderr)
    assert "Traceback" not in res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("fltune: error:")]
    assert len(lines) == 1, res.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])


@pytest.fixture
def fifo(tmp_path):
    p = tmp_path / "pipe.yaml"
    os.mkfifo(p)
    return p


@pytest.mark.parametrize("role", ["robot", "motor-log", "strain-log", "params"])
def test_fifo_as_input_is_refused_without_reading(tmp_path, fifo, role):
    out = tmp_path / "out.yaml"
    if role == "robot":
        res = _run("identify", fifo, "-o", out)
    elif role == "params":
        res = _run("export", fifo, "--format", "yaml", "-o", out)
    else:
        res = _run("identify", PAPER, f"--{role}", fifo, "-o", out)
    _assert_one_error(res, str(fifo), "FIFO")
    assert not out.exists()


@pytest.mark.parametrize("role", ["robot", "motor-log"])
def test_dev_zero_and_directories_are_refused(tmp_path, role):
    out = tmp_path / "out.yaml"
    for bad, word in (("/dev/zero", "device"), (str(tmp_path), "directory")):
        if role == "robot":
            res = _run("identify", bad, "-o", out)
        else:
            res = _run("identify", PAPER, "--motor-log", bad, "-o", out)
        if res.returncode == 2 and "Invalid value" in res.stderr:   # click refuses dirs itself
            continue
        _assert_one_error(res, bad, word)
        assert not out.exists()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupt_exits_130_with_one_line_and_no_output(tmp_path, sig):
    out = tmp_path / "model.yaml"
    model = tmp_path / "m.yaml"
    r = _run("identify", PAPER, "-o", model)
    assert r.returncode == 0, r.stderr
    proc = subprocess.Popen(_cmd("design", model, "-o", out), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env())
    # inside the design: at the start of its certificates step (its progress lines on stderr), not
    # after a fixed sleep, which a fast machine turns into a signal during the exit after the write
    head = []
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        head.append(line)
        if not line or line.startswith("design: certificates"):
            break
    proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    err = "".join(head) + err
    if proc.returncode == 0:
        pytest.skip("design finished before the signal (machine too fast)")
    assert proc.returncode == 130, (proc.returncode, err)
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.startswith("fltune: interrupted")]
    assert len(lines) == 1, err
    assert not out.exists()


MEMORY_LIMIT_BYTES = 3 * 1024 ** 3


def _limit_memory():   # runs in the child before exec
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))


@pytest.mark.parametrize("edit", [
    ("velocity_limit: 3.0", "velocity_limit: 1e-6"), ("velocity_limit: 3.0", "velocity_limit: 1e-300"),
    ("sample_rate: 1000 ", "sample_rate: 0.001 "), ("rotor_inertia: 1.81e-5", "rotor_inertia: 1e300"),
])
def test_runaway_resources_are_refused_under_a_memory_limit(tmp_path, edit):
    text = PAPER.read_text()
    assert edit[0] in text
    robot = tmp_path / "r.yaml"
    robot.write_text(text.replace(edit[0], edit[1]))
    out = tmp_path / "p.yaml"
    res = subprocess.run(_cmd("identify", robot, "-o", out), capture_output=True, text=True,
                         timeout=TIMEOUT_S, env=_env(), preexec_fn=_limit_memory)
    _assert_one_error(res, str(robot), edit[1].split(":")[0].strip())
    assert not out.exists()
