"""The time limit per point (issue 15: "status: failed when the point crashed or timed out").

A point made to hang forever (the test-only hook ``FLTUNE_TEST_SWEEP_FAULT``, fltune.scale.points)
becomes a ``failed`` row with the reason naming the limit, every other point is ``ok``, and the sweep
ends with exit 1 in bounded time: on the default (one local worker process) with a hang that sleeps,
and on a 2-worker LocalCluster with a hang that holds the GIL (the worker's event loop blocked: only
the nanny's kill ends it). Both give byte-identical results. The timed-out point is not cached, so
``--resume`` runs it and only it. Bad ``timeout_s`` / ``--timeout`` values are exit 2 naming the field.
(The same against a real ``dask scheduler`` address: tests/test_sweep_cluster.py.)
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from fltune.cli.main import main
from fltune.scale.results import read_csv_rows

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "recipes" / "paper-al-beam.yaml"
#: The limit of the tests, s: an identify point (1 mode) takes ~0.3 s on an idle core, so 15 s is
#: 50x margin on a loaded 2-core machine; the hung point sleeps forever.
LIMIT = 15
#: Wall-time bound of one sweep with a hung point: worker start-up, 3 points, the limit, the worker's
#: restart (nanny grace 4 s + a new process and its imports), with margin for a loaded machine.
WALL_BOUND_S = 240
THICKNESS = [0.003, 0.0032, 0.0035, 0.004]
REASON = f"timed out after {LIMIT} s"


def _sweep_text(paper_recipe, timeout_line: str = "") -> str:
    return (f"robot: {paper_recipe}\nstage: identify\nmodes: 1\n{timeout_line}"
            f"axes:\n  link.section.thickness: {THICKNESS}\n")


def _run(args, fault: str | None, timeout: float = WALL_BOUND_S + 60):
    """``fltune sweep ...`` in a subprocess (a regression that hangs fails instead of hanging)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env.pop("FLTUNE_TEST_SWEEP_FAULT", None)
    if fault:
        env["FLTUNE_TEST_SWEEP_FAULT"] = fault
    t = time.monotonic()
    p = subprocess.Popen([sys.executable, "-m", "fltune.cli.main", "sweep", *map(str, args), "--no-plot"],
                         env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, 9)
        p.communicate()
        pytest.fail(f"the sweep did not end within {timeout} s")
    return p.returncode, out, err, time.monotonic() - t


@pytest.fixture(scope="module")
def hung_default(tmp_path_factory):
    """Point 1 sleeps forever; default scheduler (one worker process); --timeout beats the file's."""
    d = tmp_path_factory.mktemp("hung")
    sweep = d / "s.yaml"
    sweep.write_text(_sweep_text(PAPER, "timeout_s: 3600\n"))
    rc, out, err, wall = _run([sweep, "-o", d / "s.csv", "--timeout", LIMIT], fault="1:hang")
    return d, rc, out, err, wall


def test_hung_point_is_failed_the_others_ok_exit_1(hung_default):
    d, rc, out, err, wall = hung_default
    assert rc == 1, err
    assert "one local Dask worker process" in err and f"time limit {LIMIT} s per point" in err
    rows = read_csv_rows(d / "s.csv")
    assert [r["status"] for r in rows] == ["ok", "failed", "ok", "ok"]
    assert rows[1]["reason"].startswith(REASON)          # the CLI's limit, not the file's 3600 s
    assert rows[1]["first_mode_hz"] == ""
    assert f"failed: point [0.0032]: {REASON}" in err and "Traceback" not in err
    f1 = [float(r["first_mode_hz"]) for r in rows if r["status"] == "ok"]
    assert f1 == sorted(f1) and f1[0] > 0                 # a stiffer section, a higher f1 (EI ~ h^3)
    assert wall < WALL_BOUND_S, wall
    # the timed-out point is not cached: only the three that finished are
    assert len(list((d / "s.cache").glob("*.json"))) == 3
    assert "1 failed" in out


def test_gil_holding_hang_on_two_workers_gives_the_same_rows(hung_default, tmp_path, paper_recipe):
    """A hang in native code with the GIL held (the worker cannot even answer) on a 2-worker
    LocalCluster, the limit from the sweep file: the same bytes as the default run."""
    d = hung_default[0]
    sweep = tmp_path / "s.yaml"
    sweep.write_text(_sweep_text(paper_recipe, f"timeout_s: {LIMIT}\n"))
    rc, out, err, wall = _run([sweep, "-o", tmp_path / "s.csv", "--workers", 2], fault="1:hang-gil")
    assert rc == 1, err
    assert "local Dask cluster of 2" in err
    assert wall < WALL_BOUND_S, wall
    assert (tmp_path / "s.csv").read_text() == (d / "s.csv").read_text()


def test_resume_reruns_only_the_timed_out_point(hung_default, tmp_path):
    d = hung_default[0]
    shutil.copytree(d / "s.cache", tmp_path / "s.cache")
    shutil.copy(d / "s.yaml", tmp_path / "s.yaml")
    # the three cached points would crash if they ran again; the timed-out one now runs normally
    rc, out, err, _ = _run([tmp_path / "s.yaml", "-o", tmp_path / "s.csv", "--resume", "--timeout", LIMIT],
                           fault="0:crash,2:crash,3:crash")
    assert rc == 0, err
    assert "3 points taken from the cache" in err
    rows, first = read_csv_rows(tmp_path / "s.csv"), read_csv_rows(d / "s.csv")
    assert [r["status"] for r in rows] == ["ok"] * 4
    assert [rows[i] for i in (0, 2, 3)] == [first[i] for i in (0, 2, 3)]
    assert float(first[0]["first_mode_hz"]) < float(rows[1]["first_mode_hz"]) < float(first[2]["first_mode_hz"])
    assert len(list((tmp_path / "s.cache").glob("*.json"))) == 4


@pytest.mark.parametrize("value", ["-5", "0", "'30 s'", ".inf", ".nan", "true", "null", "[10]"])
def test_bad_timeout_s_is_exit_2_naming_the_field(tmp_path, paper_recipe, value):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(_sweep_text(paper_recipe, f"timeout_s: {value}\n"))
    r = CliRunner().invoke(main, ["sweep", str(sweep), "-o", str(tmp_path / "s.csv"), "--no-plot"])
    assert r.exit_code == 2, r.output
    assert "timeout_s" in r.output and "must be a finite number of seconds > 0" in r.output
    assert "Traceback" not in r.output and not (tmp_path / "s.csv").exists()


@pytest.mark.parametrize("value", ["-1", "0", "abc", "inf", "nan"])
def test_bad_timeout_option_is_exit_2_naming_the_option(tmp_path, paper_recipe, value):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(_sweep_text(paper_recipe))
    r = CliRunner().invoke(main, ["sweep", str(sweep), "-o", str(tmp_path / "s.csv"), "--timeout", value])
    assert r.exit_code == 2, r.output
    assert "--timeout" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "s.csv").exists()


def test_default_limit_by_stage(tmp_path, paper_recipe):
    from fltune.scale.sweep_file import effective_timeout_s, load_sweep
    sweep = tmp_path / "s.yaml"
    sweep.write_text(_sweep_text(paper_recipe))
    assert effective_timeout_s(load_sweep(sweep)) == 600.0
    assert effective_timeout_s(load_sweep(sweep), 42) == 42.0
    sweep.write_text(_sweep_text(paper_recipe).replace("stage: identify", "stage: verify")
                     + "verify: {monte_carlo: 100, time_scale: 2.0}\n")
    assert effective_timeout_s(load_sweep(sweep)) == (3600.0 + 100) * 2.0


def test_engine_without_on_timeout_raises():
    """``map_ordered(timeout=...)`` on its own: a hung item is a TimeoutError, not a hang."""
    from fltune.scale.engine import map_ordered
    with pytest.raises(TimeoutError, match="timed out after 3 s"):
        map_ordered(time.sleep, [0.0, 3600.0], timeout=3)
