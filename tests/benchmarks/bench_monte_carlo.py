"""Benchmark: verify's Monte Carlo throughput on the paper recipe's robustness scenario.

Prints, from the same run:
- one core, in this process, interleaved (old, new, old, new, ...): samples/s in wall and in CPU time
  (``time.process_time``: what the machine's load changes least) of
  * the **old route**: every perturbed model from ``build_model(perturbed_robot(...), fe_check=False)``
    with the former numerics (element-by-element root scan, quadrature nodes recomputed per call), the
    linear analysis through python-control's ``interconnect`` with the band-pass edges searched per
    sample, the full free-motion metrics, and the nominal-payload second run for every sample;
  * the **new route** (today's code): perturbed models reuse the nominal shapes
    (``fltune.model.rebuild_model``), numpy-assembled closed loop (``fltune.linear.discrete_loop``),
    nominal-payload run at the corners only (``run_verify(nominal_payload="corners")``);
  the ratio of the medians, the marginal rate per Monte Carlo sample (the corners, run once, taken
  out: ``(t(N) - t(0)) / N``), and where the new route's CPU time goes (simulation loop, model,
  linear, metrics, the rest);
- 2 local Dask workers on N samples (default 1000, ``FLTUNE_BENCH_MC_N``; 0 skips it):
  * a new cluster: the workers' start-up (cluster, imports, warm-up plugin) apart from the compute;
  * a kept, warmed cluster with fltune's worker settings (:mod:`fltune.scale.worker_env`), its runs
    interleaved with one-core runs: the medians of the whole run's wall time and of the engine's
    compute time (the client's connection and plugin registration apart), and the task thread's CPU
    per sample beside the in-process one;
  * the same with Dask's worker defaults (a plain ``dask worker``), with and without the warm-up
    plugin's malloc setting;
  * two ceilings: two independent processes running the in-process Monte Carlo at once (this
    workload's), and two processes of pure Python arithmetic (this machine's).

Targets (issue 15, issue 16): >= 60 samples/s on one core; near-linear 2-worker scaling for N >= 1000
once the workers have started. Run: ``python -m pytest tests/benchmarks/bench_monte_carlo.py -s``
(``FLTUNE_BENCH_MC_SERIAL`` samples per timed one-core run, default 100, 0 skips those rows;
``FLTUNE_BENCH_MC_ROUNDS`` interleaved rounds, default 2).
"""

from __future__ import annotations

import collections
import contextlib
import math
import os
import statistics
import time
from pathlib import Path

import numpy as np
import pytest

import fltune

RECIPE = Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml"
N_SERIAL = int(os.environ.get("FLTUNE_BENCH_MC_SERIAL", "100"))
N_SCALE = int(os.environ.get("FLTUNE_BENCH_MC_N", "1000"))
ROUNDS = int(os.environ.get("FLTUNE_BENCH_MC_ROUNDS", "2"))


@pytest.fixture(scope="module")
def params():
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    return design_parameters(build_model(load_robot(RECIPE)))


# ------------------------------------------------------------------------------------ the old route
def _legacy_roots(*args, **kwargs):
    """The former eigenvalue scan (every grid cell in order, brentq on the array determinant): the
    reference that tests/test_model_rebuild.py holds the new scan to."""
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from test_model_rebuild import _scan_reference
    return _scan_reference(*args, **kwargs)


def _legacy_nodes(length_m, panels=16, order=24):
    t, w = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(0.0, length_m, panels + 1)
    h = np.diff(edges)
    return ((edges[:-1, None] + 0.5 * h[:, None] * (t[None, :] + 1.0)).ravel(),
            (0.5 * h[:, None] * w[None, :]).ravel())


@contextlib.contextmanager
def old_route():
    """Today's code with the per-sample work of the former route put back (see the module docstring)."""
    import fltune.modal as modal
    import fltune.sim.dynamics as dyn
    from fltune.model import build_model
    from fltune.stages.verify import evaluate, linear_checks, runner

    mp = pytest.MonkeyPatch()
    real_la = linear_checks.loop_analysis
    real_bp = linear_checks._bandpass

    def bandpass_uncached(params):
        linear_checks._BP_CACHE.clear()
        return real_bp(params)

    def robustness_metrics(res, meta, tip_band_m):
        fm = evaluate.free_motion_metrics(res, meta, tip_band_m)
        out = {k: fm[k] for k in ("tip_error_max_m", "residual_vibration_strain", "max_joint_velocity_rad_s",
                                  "overshoot_rad", "peak_torque_nm", "finite")}
        out["final_error_rad"] = float(abs(res.theta_d[-1] - res.theta[-1])) if fm["finite"] else math.inf
        return out
    mp.setattr(runner, "_perturbed_model",
               lambda model, robot: build_model(robot, n_modes=len(model.basis), fe_check=False))
    mp.setattr(linear_checks, "loop_analysis", lambda *a, **k: real_la(*a, **{**k, "interconnect": True}))
    mp.setattr(linear_checks, "_bandpass", bandpass_uncached)
    mp.setattr(modal, "eigenvalue_roots", _legacy_roots)
    mp.setattr(modal, "gauss_legendre_nodes", _legacy_nodes)
    mp.setattr(dyn, "_leggauss", np.polynomial.legendre.leggauss)
    mp.setattr(evaluate, "robustness_metrics", robustness_metrics)
    try:
        yield
    finally:
        mp.undo()


# ------------------------------------------------------------------------------------ timing
def _timed(params, n, old, acc=None):
    from fltune.stages.verify import run_verify, runner
    runner._CACHE.clear()
    kw = {"nominal_payload": "all"} if old else {}
    with old_route() if old else contextlib.nullcontext():
        run_verify(params, scenarios=["robustness"], monte_carlo=0, linear=False, **kw)   # imports, caches
        if acc is not None:
            acc.clear()
        t, c = time.perf_counter(), time.process_time()
        r = run_verify(params, scenarios=["robustness"], monte_carlo=n, linear=False, **kw)
        return r, time.perf_counter() - t, time.process_time() - c


@contextlib.contextmanager
def split():
    """CPU time by part of a sample (the new route): simulation loop, model, linear, metrics."""
    import fltune.sim.compiled as C
    from fltune.stages.verify import evaluate, linear_checks, runner
    acc = collections.Counter()
    mp = pytest.MonkeyPatch()

    def wrap(owner, name, label):
        real = getattr(owner, name)

        def w(*a, **k):
            t = time.process_time()
            try:
                return real(*a, **k)
            finally:
                acc[label] += time.process_time() - t
        mp.setattr(owner, name, w)
    wrap(C.CompiledLoop, "run", "simulation loop (compiled, integ's)")
    wrap(runner, "_model_for", "perturbed model")
    wrap(linear_checks, "loop_analysis", "linear analysis")
    for f in ("robustness_metrics", "collision_metrics", "human_push_metrics"):
        wrap(evaluate, f, "metrics")
    try:
        yield acc
    finally:
        mp.undo()


def test_bench_monte_carlo(params):
    if N_SERIAL > 0:
        _one_core(params)
    if N_SCALE > 0:
        _scaling(params)


def _one_core(params):
    """The one-core rows: old route against new, interleaved; the marginal rate; where the time goes."""
    from fltune.stages.verify import runner

    rates = {True: [], False: []}
    res = {}
    for _ in range(max(1, ROUNDS)):
        for old in (True, False):
            r, wall, cpu = _timed(params, N_SERIAL, old)
            n = r.scenarios["robustness"]["n_samples"]
            rates[old].append((n / wall, n / cpu, wall, cpu))
            res[old] = r
    ro, rn = res[True].scenarios["robustness"], res[False].scenarios["robustness"]
    for k, w in ro["worst"].items():                       # same physics (the nominal-payload figure apart)
        if isinstance(w, dict) and k != "tip_error_max_m_nominal_payload":
            assert rn["worst"][k]["value"] == pytest.approx(w["value"], rel=1e-9), k
    assert [(c.name, c.passed) for c in res[True].checks] == [(c.name, c.passed) for c in res[False].checks]
    _, _, c0_new = _timed(params, 0, False)
    _, _, c0_old = _timed(params, 0, True)
    n = rn["n_samples"]
    med = {k: (statistics.median(v[0] for v in rates[k]), statistics.median(v[1] for v in rates[k]),
               min(v[3] for v in rates[k])) for k in rates}
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    print(f"\nMonte Carlo, paper recipe robustness scenario ({res[False].definitions['robustness']['duration_s']:.1f} s "
          f"simulated per sample), one core, in-process, N = {N_SERIAL} (+ {rn['n_corners']} corners = {n} "
          f"samples, {2 * rn['n_corners']} corner collision/push runs), {ROUNDS} interleaved rounds, "
          f"load average {load:.1f}:")
    for k, label in ((True, "old route"), (False, "new route")):
        w, c, cbest = med[k]
        print(f"  {label}: {w:6.1f} samples/s wall, {c:6.1f} samples/s CPU (median); best CPU {n / cbest:6.1f}/s")
    print(f"  ratio new/old: x{med[False][0] / med[True][0]:.2f} wall, x{med[False][1] / med[True][1]:.2f} CPU")
    for k, c0, label in ((True, c0_old, "old"), (False, c0_new, "new")):
        marg = N_SERIAL / max(med[k][2] - c0, 1e-9)
        print(f"  marginal, corners taken out ({label}): {marg:6.1f} Monte Carlo samples per CPU-second "
              f"(corners alone {c0:.2f} s CPU)")
    best = n / med[False][2]
    print(f"  target 60 samples/s on one core: {'met' if best >= 60 else f'not met ({60 / best:.2f}x to go)'} "
          f"at N = {N_SERIAL} in CPU time")
    runner._CACHE.clear()
    with split() as acc:
        _, _, cpu = _timed(params, N_SERIAL, False, acc)
    print(f"  where the new route's CPU time goes ({cpu:.2f} s, {n} samples):")
    for k, v in acc.most_common():
        print(f"    {k:38s} {v:6.2f} s  {100 * v / cpu:5.1f} %  {1e3 * v / n:6.2f} ms/sample")
    rest = cpu - sum(acc.values())
    print(f"    {'rest (prepare, unpack, scheduling)':38s} {rest:6.2f} s  {100 * rest / cpu:5.1f} %  "
          f"{1e3 * rest / n:6.2f} ms/sample")


def _scaling(params):
    """The 2-worker rows: a new cluster (start-up apart), a kept warm cluster interleaved with one-core
    runs (medians), the same warm cluster with Dask's default worker settings, and the ceilings."""
    from fltune.scale import engine
    from fltune.stages.verify import run_verify

    _, w_serial, _ = _timed(params, N_SCALE, False)
    r2 = run_verify(params, scenarios=["robustness"], monte_carlo=N_SCALE, jobs=2, linear=False)
    n1k = r2.scenarios["robustness"]["n_samples"]
    st = dict(engine.LAST_STATS)
    comp = st.get("compute_s", math.nan)
    print(f"\n{N_SCALE} samples ({n1k} with the payload corners; each corner adds a collision and a push run), "
          f"load average {os.getloadavg()[0]:.1f}:")
    print(f"  1 core, in-process     : {w_serial:6.1f} s = {n1k / w_serial:6.1f} samples/s")
    print(f"  2 local Dask workers   : worker start-up {st.get('startup_s', float('nan')):.1f} s "
          f"(cluster + imports + warm-up, paid once), compute {comp:.1f} s = {n1k / comp:6.1f} samples/s "
          f"({st.get('n_tasks')} tasks)")
    print(f"  scaling, new cluster   : x{(n1k / comp) / (n1k / w_serial):.2f} of one core (ideal x2.00; "
          f"{os.cpu_count()} cores on this machine, shared; each worker's first task builds its "
          f"plant structure and loads the compiled loop)")
    settings = (("fltune", "fltune's settings"),
                ("dask", "Dask's worker defaults"),
                ("before", "before (batches of <= 16, Dask's defaults)"))
    rows = {k: [] for k, _ in settings}
    for rnd in range(max(1, ROUNDS)):       # one core, then each 2-worker setting, interleaved
        _, w1, c1 = _timed(params, N_SCALE, False)
        k1, runs = engine.LAST_STATS["compute_s"], engine.LAST_STATS["n_tasks"]   # in-process: one per run
        for key, _ in settings:
            w2, r3, cpu = _warm_cluster(params, key)
            k2 = engine.LAST_STATS["compute_s"]
            assert r3.scenarios["robustness"]["worst"] == r2.scenarios["robustness"]["worst"]   # same physics
            rows[key].append((w1 / w2, k1 / k2, n1k / w2, n1k / w1, cpu, c1 / runs, engine.LAST_STATS["n_tasks"]))
    med = {k: [statistics.median(r[i] for r in v) for i in range(6)] for k, v in rows.items()}
    f = med["fltune"]
    print(f"  2 workers, warm cluster: {f[2]:6.1f} samples/s against {f[3]:6.1f} on one core (medians of "
          f"{max(1, ROUNDS)} interleaved rounds; client wall time, scheduling included)")
    print(f"  scaling once started   : x{f[0]:.2f} of one core in wall time (median; rounds "
          + ", ".join(f"x{r[0]:.2f}" for r in rows["fltune"]) + "; ideal x2.00)")
    print(f"  scaling, compute only  : x{f[1]:.2f} (median; rounds "
          + ", ".join(f"x{r[1]:.2f}" for r in rows["fltune"]) + "; the engine's compute time: task "
          f"preparation and the client's connection apart)")
    print(f"  task-thread CPU        : {1e3 * f[4]:.2f} ms per run on the workers (their task threads) "
          f"against {1e3 * f[5]:.2f} ms per run in-process (the whole process)")
    print("  warm 2-worker settings : scaling in wall time (median, rounds), task-thread CPU per run, tasks")
    for key, label in settings:
        m = med[key]
        print(f"    {label:44s} x{m[0]:.2f} (" + ", ".join(f"x{r[0]:.2f}" for r in rows[key])
              + f"), {1e3 * m[4]:.2f} ms/run, {rows[key][-1][6]} tasks")
    _malloc_rows(params)
    _idle_rows()
    plain, rounds = _two_plain_processes(params)
    print(f"  ceiling, this workload : x{plain:.2f} (median; rounds " + ", ".join(f"x{r:.2f}" for r in rounds)
          + "; two independent processes each running the same in-process Monte Carlo at once, samples "
          "over the time to the last finish, against one alone)")
    print(f"  ceiling, this machine  : x{_machine_ceiling():.2f} (two processes of pure Python arithmetic "
          f"against one, same run)")


def _task_thread_timer():
    """Worker side: wrap the engine's batch runner so that it adds up its thread's CPU time."""
    import time as _t

    from fltune.scale import engine as _e
    real = getattr(_e._run_batch, "__wrapped__", _e._run_batch)
    acc = _e._WORKER_STATE.setdefault("bench_cpu", [0.0, 0])
    acc[:] = [0.0, 0]

    def timed(fn, batch):
        c = _t.thread_time()
        try:
            return real(fn, batch)
        finally:
            acc[0] += _t.thread_time() - c
            acc[1] += len(batch)
    timed.__wrapped__ = real
    _e._run_batch = timed
    return True


def _task_thread_cpu():
    from fltune.scale import engine as _e
    return tuple(_e._WORKER_STATE.get("bench_cpu", (0.0, 0)))


def _warm_cluster(params, settings: str):
    """One kept LocalCluster of 2 workers, warmed by a short run, then timed on N_SCALE samples.

    ``settings``: ``"fltune"`` (the worker settings of fltune's own clusters), ``"dask"`` (Dask's
    defaults and a warm-up plugin that leaves malloc alone) or ``"before"`` (that, and the batches
    before guided batching: ``min(16, ceil(N / (4 x workers)))`` runs each). Returns (wall s, result,
    task-thread CPU s per sample)."""
    import dask
    from distributed import Client, LocalCluster

    from fltune.scale import engine
    from fltune.stages.verify import run_verify
    cfg = engine._local_config(None) if settings == "fltune" else {}
    mp = pytest.MonkeyPatch()
    # the kept cluster is reached by its address, but stands in for fltune's own LocalCluster: its cap
    mp.setattr(engine, "MAX_BATCH_REMOTE", engine.MAX_BATCH)
    if settings == "fltune":      # a plain Dask cluster earlier in this process left its variable here
        mp.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    else:                         # Dask's defaults: the plugin leaves glibc's threshold alone
        mp.setattr(engine, "RELAX_MALLOC_TRIM", False)
    if settings == "before":
        mp.setattr(engine, "_batches", lambda items, n_workers, size, cap=None: [
            list(enumerate(items))[k:k + b] for b in [min(16, max(1, math.ceil(len(items) / (4 * n_workers))))]
            for k in range(0, len(items), b)])
    with contextlib.ExitStack() as undo, dask.config.set(cfg), LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                            dashboard_address=None) as lc, \
            Client(lc) as client, engine.use_scheduler(lc.scheduler_address):
        undo.callback(mp.undo)
        # the warm-up plugin: registered by the engine on each run (engine.RELAX_MALLOC_TRIM above)
        run_verify(params, scenarios=["robustness"], monte_carlo=40, linear=False)      # warm both workers
        client.run(_task_thread_timer)
        t = time.perf_counter()
        r = run_verify(params, scenarios=["robustness"], monte_carlo=N_SCALE, linear=False)
        wall = time.perf_counter() - t
        spent = client.run(_task_thread_cpu).values()
    cpu, n = sum(c for c, _ in spent), sum(k for _, k in spent)
    return wall, r, cpu / max(n, 1)


#: a child process running the in-process Monte Carlo (argv: params pickle, start-signal path, N,
#: "relax" to call relax_malloc_trim first); prints "ready", then "<samples/s> <CPU s per sample>
#: <start epoch s> <end epoch s> <samples>"
_PLAIN_CHILD = """
import os, pickle, sys, time
if len(sys.argv) > 4 and sys.argv[4] == "relax":
    from fltune.scale.worker_env import relax_malloc_trim
    relax_malloc_trim()
from fltune.stages.verify import run_verify
params = pickle.load(open(sys.argv[1], "rb"))
run_verify(params, scenarios=["robustness"], monte_carlo=40, linear=False)
print("ready", flush=True)
while not os.path.exists(sys.argv[2]):
    time.sleep(0.005)
t, c, t0 = time.perf_counter(), time.process_time(), time.time()
r = run_verify(params, scenarios=["robustness"], monte_carlo=int(sys.argv[3]), linear=False)
n = r.scenarios["robustness"]["n_samples"]
print(n / (time.perf_counter() - t), (time.process_time() - c) / n, t0, time.time(), n, flush=True)
"""


def _plain_processes(params, runs, n=None):
    """Child processes of :data:`_PLAIN_CHILD`, all started together: ``runs`` is a list of
    ``(extra environment, relax)``; returns ``[(samples/s, CPU s per sample, start, end, samples)]``."""
    import pickle
    import subprocess
    import sys
    import tempfile
    n = N_SCALE if n is None else n
    with tempfile.TemporaryDirectory() as tmp:
        pk = os.path.join(tmp, "params.pkl")
        with open(pk, "wb") as f:
            pickle.dump(params, f)
        go = os.path.join(tmp, "go")
        procs = []
        for extra, relax in runs:
            env = {k: v for k, v in os.environ.items() if k != "MALLOC_TRIM_THRESHOLD_"}
            env.update({"OPENBLAS_NUM_THREADS": "1", **extra})
            procs.append(subprocess.Popen([sys.executable, "-c", _PLAIN_CHILD, pk, go, str(n),
                                           "relax" if relax else "-"], env=env, stdout=subprocess.PIPE,
                                          text=True))
        try:
            for p in procs:
                assert p.stdout.readline().strip() == "ready"
            Path(go).touch()
            out = [tuple(float(v) for v in p.stdout.readline().split()) for p in procs]
        finally:
            for p in procs:
                p.wait(timeout=120)
    return out


def _two_plain_processes(params) -> tuple[float, list[float]]:
    """This workload's own ceiling: two independent processes run the in-process Monte Carlo at the same
    time. Their samples over the time from the first start to the last finish, against one process
    alone; one and two alternated over the rounds. Returns (median, rounds)."""
    ratios = []
    for _ in range(max(1, ROUNDS)):
        (_, _, a0, a1, na), = _plain_processes(params, [({}, False)])
        two = _plain_processes(params, [({}, False), ({}, False)])
        span = max(r[3] for r in two) - min(r[2] for r in two)
        ratios.append((sum(r[4] for r in two) / span) / (na / (a1 - a0)))
    return statistics.median(ratios), ratios


def _malloc_rows(params) -> None:
    """One process at a time (no contention): CPU per Monte Carlo sample without Dask's
    MALLOC_TRIM_THRESHOLD_, with it, and with it plus relax_malloc_trim; interleaved, medians."""
    trim = {"MALLOC_TRIM_THRESHOLD_": "65536"}
    cases = (("glibc defaults", {}, False), ("MALLOC_TRIM_THRESHOLD_=65536", trim, False),
             ("same, then relax_malloc_trim", trim, True))
    got = {label: [] for label, _, _ in cases}
    for _ in range(max(1, ROUNDS)):
        for label, extra, relax in cases:
            got[label].append(_plain_processes(params, [(extra, relax)])[0][1])
    base = statistics.median(got[cases[0][0]])
    print("  glibc trim threshold   : CPU per sample of one process running the Monte Carlo in-process "
          f"(N = {N_SCALE}, medians of {max(1, ROUNDS)} interleaved rounds):")
    for label, _, _ in cases:
        v = statistics.median(got[label])
        print(f"    {label:30s} {1e3 * v:6.2f} ms/sample  x{v / base:.3f}")


_IDLE_CHILD = """
import sys, time, dask, psutil
from fltune.scale import engine
if __name__ == "__main__":
    cfg = engine._local_config(None) if sys.argv[1] == "fltune" else {}
    from distributed import Client, LocalCluster
    with dask.config.set(cfg), LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as lc, \
            Client(lc):
        time.sleep(2.0)
        me = psutil.Process()
        ws = [p for p in me.children(recursive=True) if "resource_tracker" not in " ".join(p.cmdline())]
        cpu = lambda p: sum(p.cpu_times()[:2])
        a = [cpu(me)] + [cpu(p) for p in ws]
        time.sleep(float(sys.argv[2]))
        b = [cpu(me)] + [cpu(p) for p in ws]
        print(*(y - x for x, y in zip(a, b)))
"""


def _idle_rows(seconds: float = 8.0) -> None:
    """An idle 2-worker LocalCluster's background CPU, Dask's defaults against fltune's settings."""
    import subprocess
    import sys
    print(f"  idle 2-worker cluster  : background CPU over {seconds:.0f} s, % of one core "
          "(client process = scheduler + nannies; each worker)")
    for which in ("dask", "fltune"):
        out = subprocess.run([sys.executable, "-c", _IDLE_CHILD, which, str(seconds)], capture_output=True,
                             text=True, timeout=120, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
        vals = [float(v) for v in out.stdout.split()]
        label = "Dask's defaults" if which == "dask" else "fltune's settings"
        print(f"    {label:18s} client {100 * vals[0] / seconds:4.1f} %, workers "
              + ", ".join(f"{100 * v / seconds:4.1f} %" for v in vals[1:]))


def _spin(n: int) -> float:
    s = 0.0
    for i in range(n):
        s += i * 0.5
    return s


def _machine_ceiling(n: int = 20_000_000) -> float:
    """What two processes get over one on this machine for CPU-bound work with no communication."""
    import multiprocessing
    t = time.perf_counter()
    _spin(n)
    one = time.perf_counter() - t
    with multiprocessing.get_context("fork").Pool(2) as pool:
        t = time.perf_counter()
        pool.map(_spin, [n, n])
        two = time.perf_counter() - t
    return 2.0 * one / two
