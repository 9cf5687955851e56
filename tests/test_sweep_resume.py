"""Resume: a sweep killed midway (SIGKILL, after k rows are cached) loses nothing that finished,
``--resume`` runs only the rest, and the result equals an uninterrupted run byte for byte. Ctrl-C
(SIGINT) is exit 130 with the finished points kept.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from fltune.cli.main import main

REPO = Path(__file__).resolve().parents[1]
N_POINTS = 12


def _sweep_file(tmp_path, paper_recipe) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(f"robot: {paper_recipe}\nstage: identify\nmodes: 4\naxes:\n"
                 "  link.section.thickness: {range: [0.003, 0.0036], count: 6}\n  payload.mass: [0.0, 0.04]\n")
    return p


def _start(sweep: Path, out: Path) -> subprocess.Popen:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.Popen([sys.executable, "-m", "fltune.cli.main", "sweep", str(sweep), "-o", str(out),
                             "--no-plot"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def _wait_cached(p: subprocess.Popen, cache: Path, k: int, timeout: float = 90) -> int:
    deadline = time.monotonic() + timeout
    while True:
        n = len(list(cache.glob("*.json"))) if cache.is_dir() else 0
        if n >= k:
            return n
        assert p.poll() is None, f"sweep ended before {k} rows were cached: {p.communicate()[1]}"
        assert time.monotonic() < deadline, "timed out waiting for cached rows"
        time.sleep(0.02)


def _stop(p: subprocess.Popen, sig) -> int:
    try:
        os.killpg(p.pid, sig)
    except ProcessLookupError:
        pass
    try:
        p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate(timeout=10)
    return p.returncode


def _full(tmp_path, sweep) -> str:
    r = CliRunner().invoke(main, ["sweep", str(sweep), "-o", str(tmp_path / "full.csv"), "--no-plot"])
    assert r.exit_code == 0, r.output
    return (tmp_path / "full.csv").read_text()


def test_resume_after_kill_equals_full_run(tmp_path, paper_recipe):
    sweep = _sweep_file(tmp_path, paper_recipe)
    out = tmp_path / "part.csv"
    cache = tmp_path / "part.cache"
    p = _start(sweep, out)
    k = _wait_cached(p, cache, 3)
    _stop(p, signal.SIGKILL)
    n_cached = len(list(cache.glob("*.json")))
    assert k <= n_cached < N_POINTS, n_cached            # killed midway
    assert not out.exists()                              # no half-written results
    assert not list(cache.glob(".*.tmp"))                # no half-written cache entry
    r = CliRunner().invoke(main, ["sweep", str(sweep), "-o", str(out), "--resume", "--no-plot"])
    assert r.exit_code == 0, r.output
    assert f"{n_cached} points taken from the cache" in r.output
    assert out.read_text() == _full(tmp_path, sweep)
    assert len(list(cache.glob("*.json"))) == N_POINTS


def test_interrupt_is_exit_130_and_keeps_finished_points(tmp_path, paper_recipe):
    sweep = _sweep_file(tmp_path, paper_recipe)
    out = tmp_path / "int.csv"
    p = _start(sweep, out)
    _wait_cached(p, tmp_path / "int.cache", 2)
    rc = _stop(p, signal.SIGINT)
    if rc == 0:   # pragma: no cover - the machine finished the sweep before the signal landed
        pytest.skip("sweep finished before SIGINT")
    assert rc == 130
    assert len(list((tmp_path / "int.cache").glob("*.json"))) >= 2
    assert not out.exists()


def test_resume_with_an_added_axis_reuses_equal_points(tmp_path, paper_recipe):
    """V = 3.0 is the base robot's value: those points are the same points and come from the cache,
    with the new axis column filled in; the result equals a fresh run of the larger sweep."""
    a = tmp_path / "a.yaml"
    a.write_text(f"robot: {paper_recipe}\nstage: identify\naxes:\n  link.section.thickness: [0.003, 0.0032]\n")
    b = tmp_path / "b.yaml"
    b.write_text(f"robot: {paper_recipe}\nstage: identify\naxes:\n  link.section.thickness: [0.003, 0.0032]\n"
                 "  controller.velocity_limit: [3.0, 2.5]\n")
    cache = tmp_path / "shared.cache"
    run = lambda f, out, *x: CliRunner().invoke(main, ["sweep", str(f), "-o", str(out), "--cache-dir", str(cache),
                                                       "--no-plot", *x])
    assert run(a, tmp_path / "a.csv").exit_code == 0
    r = run(b, tmp_path / "b.csv", "--resume")
    assert r.exit_code == 0 and "2 points taken from the cache" in r.output, r.output
    fresh = CliRunner().invoke(main, ["sweep", str(b), "-o", str(tmp_path / "fresh.csv"), "--no-plot"])
    assert fresh.exit_code == 0
    assert (tmp_path / "b.csv").read_text() == (tmp_path / "fresh.csv").read_text()
