"""A real Dask cluster on 127.0.0.1: ``dask scheduler`` + two ``dask worker`` subprocesses (free
ports, bounded in time, torn down). A sweep against the scheduler's address equals the in-process
sweep byte for byte, and a sweep whose workers are killed mid-run still completes with every row.
"""

from __future__ import annotations

import json

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

REPO = Path(__file__).resolve().parents[1]
N_POINTS = 10


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    return env


def _kill_group(p: subprocess.Popen) -> None:
    if p.poll() is None:
        try:
            os.killpg(p.pid, signal.SIGTERM)
            p.wait(timeout=10)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait(timeout=10)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    log = tmp_path_factory.mktemp("dask")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [subprocess.Popen(dask + ["--host", "127.0.0.1", "--port", str(port), "--dashboard-address", ":0"],
                              env=_env(), stdout=open(log / "scheduler.log", "w"), stderr=subprocess.STDOUT,
                              start_new_session=True)]
    try:
        for k in range(2):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", addr, "--nthreads", "1", "--nworkers", "1",
                 "--host", "127.0.0.1", "--dashboard-address", ":0", "--death-timeout", "60"],
                env=_env(), stdout=open(log / f"worker{k}.log", "w"), stderr=subprocess.STDOUT,
                start_new_session=True))
        client = None
        deadline = time.monotonic() + 90
        while client is None:
            try:
                client = distributed.Client(addr, timeout="5s")
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        client.wait_for_workers(2, timeout=90)
        yield addr, client
        client.close()
    finally:
        for p in reversed(procs):
            _kill_group(p)


def _sweep_file(tmp_path, paper_recipe) -> Path:
    th = [round(0.0030 + 0.0001 * k, 5) for k in range(N_POINTS // 2)]
    p = tmp_path / "s.yaml"
    p.write_text(f"robot: {paper_recipe}\nstage: identify\naxes:\n  link.section.thickness: {th}\n"
                 "  payload.mass: [0.01, 0.03]\n")
    return p


def _fltune(*args, env=None, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "fltune.cli.main", *args], env={**_env(), **(env or {})},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True, **kw)


def _serial(tmp_path, sweep) -> str:
    from click.testing import CliRunner
    from fltune.cli.main import main
    r = CliRunner().invoke(main, ["sweep", str(sweep), "-o", str(tmp_path / "serial.csv"), "--no-plot"])
    assert r.exit_code == 0, r.output
    return (tmp_path / "serial.csv").read_text()


def test_sweep_on_a_dask_scheduler_equals_serial(cluster, tmp_path, paper_recipe):
    addr, _ = cluster
    sweep = _sweep_file(tmp_path, paper_recipe)
    p = _fltune("sweep", str(sweep), "-o", str(tmp_path / "dist.csv"), "--scheduler", addr, "--no-plot")
    try:
        out, err = p.communicate(timeout=120)
    finally:
        _kill_group(p)
    assert p.returncode == 0, err
    assert f"the Dask scheduler at {addr}" in err
    assert (tmp_path / "dist.csv").read_text() == _serial(tmp_path, sweep)


def test_workers_killed_mid_sweep_the_sweep_completes(cluster, tmp_path, paper_recipe):
    addr, client = cluster
    sweep = _sweep_file(tmp_path, paper_recipe)
    cache = tmp_path / "dist.cache"
    pids = list(client.run(os.getpid).values())
    assert len(pids) == 2
    p = _fltune("sweep", str(sweep), "-o", str(tmp_path / "dist.csv"), "--scheduler", addr, "--no-plot")
    try:
        deadline = time.monotonic() + 90
        while not (cache.is_dir() and any(cache.glob("*.json"))):
            assert p.poll() is None, p.communicate()[1]
            assert time.monotonic() < deadline, "no point finished"
            time.sleep(0.05)
        done_at_kill = len(list(cache.glob("*.json")))
        for pid in pids:                 # both worker processes die (their nannies restart them)
            os.kill(pid, signal.SIGKILL)
        out, err = p.communicate(timeout=150)
    finally:
        _kill_group(p)
    assert done_at_kill < N_POINTS       # the kill happened with points still to run
    assert p.returncode == 0, err
    assert (tmp_path / "dist.csv").read_text() == _serial(tmp_path, sweep)
    client.wait_for_workers(2, timeout=60)
    assert set(client.run(os.getpid).values()).isdisjoint(pids)   # new worker processes did the rest


def test_hung_point_on_the_scheduler_is_failed_and_its_worker_restarted(cluster, tmp_path, paper_recipe):
    """A point that hangs holding the GIL (test-only hook, carried by the task, so the workers need no
    setting): a ``failed`` row naming the limit, every other row equal to the serial run, exit 1; the
    worker that ran it is restarted by its nanny, so the cluster is back to 2 workers."""
    addr, client = cluster
    client.wait_for_workers(2, timeout=60)
    sweep = _sweep_file(tmp_path, paper_recipe)
    before = set(client.run(os.getpid).values())
    p = _fltune("sweep", str(sweep), "-o", str(tmp_path / "dist.csv"), "--scheduler", addr, "--no-plot",
                "--timeout", "20", env={"FLTUNE_TEST_SWEEP_FAULT": "3:hang-gil"})
    try:
        out, err = p.communicate(timeout=240)
    finally:
        _kill_group(p)
    assert p.returncode == 1, err
    rows = (tmp_path / "dist.csv").read_text().splitlines()
    serial = _serial(tmp_path, sweep).splitlines()
    assert len(rows) == len(serial) == N_POINTS + 1
    assert [r for k, r in enumerate(rows) if k != 4] == [r for k, r in enumerate(serial) if k != 4]
    assert ",failed,timed out after 20 s" in rows[4]
    client.wait_for_workers(2, timeout=90)
    after = set(client.run(os.getpid).values())
    assert len(after) == 2 and len(after & before) == 1   # the hung worker was replaced, the other kept


def test_verify_monte_carlo_on_the_scheduler_equals_serial(cluster, paper_recipe):
    """``fltune verify --scheduler ADDRESS`` is ``use_scheduler(ADDRESS)`` around run_verify."""
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.scale.engine import use_scheduler
    from fltune.stages.verify import run_verify
    addr, client = cluster
    params = design_parameters(build_model(load_robot(paper_recipe)), circle=False, payload_points=2,
                               sweep_points=100)
    kw = dict(scenarios=["robustness"], monte_carlo=6, seed=5, time_scale=0.3, linear=False)
    serial = run_verify(params, **kw).to_dict()
    with distributed.get_task_stream(client=client) as stream, use_scheduler(addr):
        dist = run_verify(params, **kw).to_dict()
    assert any(t["key"].startswith("_run_batch") for t in stream.data)   # it did run on the cluster
    assert json.dumps(serial, sort_keys=True) == json.dumps(dist, sort_keys=True)   # NaN-safe equality
    rob = serial["scenarios"]["robustness"]
    assert rob["n_samples"] == rob["n_corners"] + 6
    # plain ``dask worker``s start with the nanny's MALLOC_TRIM_THRESHOLD_=65536; the warm-up plugin
    # raised glibc's trim threshold on each (fltune.scale.worker_env)
    from fltune.scale.engine import _worker_info
    info = client.run(_worker_info)
    assert client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_")) == {w: "65536" for w in info}
    assert {w: i["malloc_trim"] for w, i in info.items()} == {w: "raised" for w in info}


def test_bad_scheduler_is_exit_2_before_any_work(tmp_path, paper_recipe):
    port = _free_port()          # nothing listens there
    sweep = _sweep_file(tmp_path, paper_recipe)
    for cmd in (["sweep", str(sweep), "--scheduler", f"tcp://127.0.0.1:{port}"],
                ["sweep", str(sweep), "--scheduler", "ftp://x:1"],
                ["verify", str(tmp_path / "missing.yaml"), "--scheduler", f"127.0.0.1:{port}"]):
        p = _fltune(*cmd)
        out, err = p.communicate(timeout=60)
        assert p.returncode == 2, err
        assert "--scheduler" in err and "Traceback" not in err
    assert not (tmp_path / "s-results.csv").exists()


def test_verify_monte_carlo_worker_killed_mid_batch_equals_serial(cluster, paper_recipe):
    """Monte Carlo batches on a scheduler: a worker killed while it runs a batch is replaced by its
    nanny and the batch reruns (the scheduler's retry); the verify result equals the serial one."""
    import threading

    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.scale.engine import use_scheduler
    from fltune.stages.verify import run_verify
    addr, client = cluster
    client.wait_for_workers(2, timeout=90)
    params = design_parameters(build_model(load_robot(paper_recipe)), circle=False, payload_points=2,
                               sweep_points=100)
    kw = dict(scenarios=["robustness"], monte_carlo=8, seed=7, time_scale=0.3, linear=False)
    serial = run_verify(params, **kw).to_dict()
    pids = client.run(os.getpid)
    out: dict = {}

    def dist():
        try:
            with use_scheduler(addr):
                out["result"] = run_verify(params, **kw).to_dict()
        except BaseException as exc:   # noqa: BLE001 - reported by the assertion below
            out["error"] = exc
    t = threading.Thread(target=dist, daemon=True)
    t.start()
    deadline = time.monotonic() + 120
    busy = []
    while not busy:
        assert t.is_alive(), out
        assert time.monotonic() < deadline, "no batch started on the cluster"
        busy = [w for w, keys in client.processing().items() if any(str(k).startswith("_run_batch") for k in keys)]
        time.sleep(0.05)
    os.kill(pids[busy[0]], signal.SIGKILL)          # a worker dies with a batch on it
    t.join(timeout=240)
    assert not t.is_alive(), "verify did not finish after the worker was killed"
    assert "error" not in out, out.get("error")
    assert json.dumps(serial, sort_keys=True) == json.dumps(out["result"], sort_keys=True)
    client.wait_for_workers(2, timeout=90)
    assert pids[busy[0]] not in client.run(os.getpid).values()
