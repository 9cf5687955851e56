"""Benchmark: full ``fltune verify`` and ``fltune tune`` wall time on the paper recipe; Monte Carlo
throughput (runs/s) with 1 and 2 jobs. Prints figures.

Run: ``python -m pytest tests/benchmarks/bench_verify.py -s``
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import fltune

RECIPE = Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml"


@pytest.fixture(scope="module")
def params_file(tmp_path_factory):
    from fltune.stages.design import design_parameters
    from fltune.fileio import atomic_write_text, dump_yaml
    from fltune.model import build_model
    from fltune.robot import load_robot
    p = tmp_path_factory.mktemp("bench") / "params.yaml"
    atomic_write_text(p, dump_yaml(design_parameters(build_model(load_robot(RECIPE)))))
    return p


def _wall(cmd) -> tuple[float, int]:
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    return time.perf_counter() - t, r.returncode


def test_bench_verify_and_tune(params_file, tmp_path):
    fl = [sys.executable, "-m", "fltune.cli.main"]
    w1, rc1 = _wall(fl + ["verify", str(params_file), "--json"])
    w2, rc2 = _wall(fl + ["verify", str(params_file), "--json", "--jobs", "2"])
    w3, rc3 = _wall(fl + ["verify", str(params_file), "--report", str(tmp_path / "rep"), "--jobs", "2"])
    wt, rct = _wall(fl + ["tune", "--out", str(tmp_path / "tune")])
    print(f"\nfltune verify (all scenarios, payload corners), 1 job : {w1:6.1f} s (exit {rc1})")
    print(f"fltune verify (all scenarios, payload corners), 2 jobs: {w2:6.1f} s (exit {rc2})")
    print(f"fltune verify --report, 2 jobs                       : {w3:6.1f} s (exit {rc3})")
    print(f"fltune tune (default: Monte Carlo 16, 1 job)          : {wt:6.1f} s (exit {rct})")
    print(f"load average (1 min) after the runs                   : {os.getloadavg()[0]:6.1f}")
    assert rc1 in (0, 1) and rc2 in (0, 1) and rc3 in (0, 1) and rct in (0, 1)


@pytest.mark.parametrize("jobs", [1, 2])
def test_bench_monte_carlo_throughput(params_file, jobs):
    from fltune.params import load_params
    from fltune.stages.verify import run_verify
    params = load_params(params_file)
    run_verify(params, scenarios=["robustness"], monte_carlo=0, linear=False)   # warm caches/imports
    n = 100
    t = time.perf_counter()
    r = run_verify(params, scenarios=["robustness"], monte_carlo=n, jobs=jobs, linear=False)
    wall = time.perf_counter() - t
    runs = r.scenarios["robustness"]["n_samples"]
    sim_s = runs * r.definitions["robustness"]["duration_s"]
    print(f"\nMonte Carlo, {jobs} job(s): {runs} runs in {wall:.1f} s = {runs / wall:.2f} runs/s "
          f"({sim_s / wall:.0f}x real time, each run {r.definitions['robustness']['duration_s']:.1f} s "
          f"simulated + model build + discrete poles)")


# ------------------------------------------------------------------------------ tune, beside main's tree
#: runs ``fltune tune`` with every progress step's wall and CPU time (this process plus the children it
#: waited for: tune's forked helpers) written to the JSON file argv[1]; the same wrapper for both trees
_STEP_TIMER = r"""
import json, resource, sys, time
import fltune.cli.progress as P
def own():
    s = resource.getrusage(resource.RUSAGE_SELF)
    return s.ru_utime + s.ru_stime
def cpu():
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own() + c.ru_utime + c.ru_stime
steps = {}
orig = P.StepProgress.step
import contextlib
@contextlib.contextmanager
def step(self, name, detail=""):
    w, c, o = time.perf_counter(), cpu(), own()
    with orig(self, name, detail) as s:
        yield s
    steps[name] = (time.perf_counter() - w, cpu() - c, own() - o)
P.StepProgress.step = step
out, sys.argv = sys.argv[1], ["fltune"] + sys.argv[2:]
import atexit
t0, c0 = time.perf_counter(), cpu()
atexit.register(lambda: open(out, "w").write(json.dumps({"steps": steps, "wall": time.perf_counter() - t0,
                                                          "cpu": cpu() - c0, "own_cpu": own()})))
from fltune.cli.main import main
main()
"""


def _main_tree(dest: Path) -> Path | None:
    root = Path(fltune.__file__).resolve().parent.parent
    arch = subprocess.run(["git", "-C", str(root), "archive", "main", "fltune", "recipes", "docs"],
                          capture_output=True)
    if arch.returncode != 0:
        return None
    dest.mkdir(parents=True, exist_ok=True)
    subprocess.run(["tar", "-x", "-C", str(dest)], input=arch.stdout, check=True)
    return dest


def _tune_timed(tree: Path, out: Path, stats: Path) -> dict:
    import json
    import os
    import resource
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    # cwd outside both trees: ``python -c`` puts the working directory first on sys.path
    r = subprocess.run([sys.executable, "-c", _STEP_TIMER, str(stats), "tune", str(RECIPE), "--out-dir", str(out)],
                       capture_output=True, text=True, env=env, cwd=str(out.parent))
    wall = time.perf_counter() - t
    c2 = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert r.returncode in (0, 1), r.stderr[-2000:]
    d = json.loads(stats.read_text())
    d["process_wall"] = wall            # with the interpreter's start and the imports
    d["process_cpu"] = (c2.ru_utime + c2.ru_stime) - (c.ru_utime + c.ru_stime)
    d["timings"] = json.loads((out / "tune-summary.json").read_text())["timings_s"]
    return d


def test_bench_tune_stages_beside_main(tmp_path):
    """``fltune tune`` on the paper recipe (defaults: 16 Monte Carlo samples, sensitivity, second verify),
    this tree and main's tree interleaved (warm compiled-code cache: one untimed run each first), median
    of ``FLTUNE_BENCH_ROUNDS`` rounds (default 3): wall and CPU (user+sys, forked helpers included) per
    step and in total, and the load."""
    import json
    import os
    import statistics
    ROUNDS = int(os.environ.get("FLTUNE_BENCH_ROUNDS", "3"))
    main = _main_tree(tmp_path / "main-tree")
    if main is None:
        pytest.skip("no main branch to compare with")
    here = Path(fltune.__file__).resolve().parent.parent
    trees = {"main": main, "this": here}
    for name, tree in trees.items():        # warm-up: compiled loops in the cache, files in the page cache
        _tune_timed(tree, tmp_path / f"warm-{name}", tmp_path / f"warm-{name}.json")
    runs: dict = {k: [] for k in trees}
    loads = []
    for rnd in range(ROUNDS):
        for name, tree in trees.items():
            loads.append(os.getloadavg()[0])
            runs[name].append(_tune_timed(tree, tmp_path / f"{name}-{rnd}", tmp_path / f"{name}-{rnd}.json"))
    for name in trees:                       # same files (no timings) as a sanity check of the comparison
        a = json.loads((tmp_path / f"{name}-0" / "verify" / "metrics.json").read_text())
        b = json.loads((tmp_path / "main-0" / "verify" / "metrics.json").read_text())
        # the same checks and verdict (values may differ in the last digits when main holds other
        # branches' numerics; tests/test_tune_speed.py compares the files with the branch's base)
        assert [c["name"] for c in a["checks"]] == [c["name"] for c in b["checks"]] and a["passed"] == b["passed"]
    med = statistics.median
    # on an idle 2-core machine the tune process's own CPU is the floor of its wall time
    print(f"\nfltune tune, paper recipe, median of {ROUNDS} interleaved rounds (load average {min(loads):.1f}-"
          f"{max(loads):.1f}); wall / CPU (user+sys) in s")
    steps = list(dict.fromkeys(k for r in runs["main"] + runs["this"] for k in r["timings"]))
    print(f"  {'step':<24} {'main wall':>10} {'this wall':>10} {'main CPU':>10} {'this CPU':>10}"
          f" {'this own':>10}   (own: the tune process without its forked helpers)")
    for s in steps:
        def col(name, i):
            vals = [r["steps"][s][i] if s in r["steps"] else r["timings"].get(s) for r in runs[name]]
            vals = [v for v in vals if v is not None]
            if i >= 1 and not all(s in r["steps"] for r in runs[name]):
                return "(child)" if vals else "-"
            return f"{med(vals):.2f}" if vals else "-"
        print(f"  {s:<24} {col('main', 0):>10} {col('this', 0):>10} {col('main', 1):>10} {col('this', 1):>10}"
              f" {col('this', 2):>10}")
    for key, what in (("process_wall", "whole process, wall"), ("process_cpu", "whole process, CPU"),
                      ("own_cpu", "tune process alone, CPU")):
        m, t = med(r[key] for r in runs["main"]), med(r[key] for r in runs["this"])
        print(f"  {what:<24} {m:10.2f} {t:10.2f}   ratio main/this {m / t:.2f}")
