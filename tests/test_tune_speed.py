"""tune's speed-ups change no number: the parallel route (forked children, shared simulations), the
serial route and the tree this branch started from (``git merge-base HEAD main``, when it differs)
write the same files;
verify simulates each distinct (plant, controller, scenario) once and gives the same JSON as when it
simulates every task.

Short settings (``--time-scale 0.3 --monte-carlo 2``) with everything tune runs by default: both gain
sets, the second verify, the sensitivity study, the report.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import fltune

ROOT = Path(fltune.__file__).resolve().parent.parent
RECIPE = ROOT / "fltune" / "recipes" / "paper-al-beam.yaml"
SHORT = ["--time-scale", "0.3", "--monte-carlo", "2", "--jobs", "1"]


def _tune(tree: Path, out: Path, parallel: bool) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1",
           "FLTUNE_TUNE_PARALLEL": "1" if parallel else "0"}
    return subprocess.run([sys.executable, "-m", "fltune.cli.main", "tune", str(RECIPE), "--out-dir", str(out),
                           *SHORT], capture_output=True, text=True, env=env, cwd=str(out.parent), timeout=900)


def _normalised(out: Path) -> dict[str, bytes]:
    """Every file of a tune run; the summary without its timings, the report's docs links by page name."""
    files = {}
    for f in sorted(out.rglob("*")):
        if not f.is_file():
            continue
        rel = str(f.relative_to(out))
        data = f.read_bytes()
        if rel == "tune-summary.json":
            d = json.loads(data)
            d.pop("timings_s")
            data = json.dumps(d, sort_keys=True).encode()
        elif rel.endswith(".html"):
            data = re.sub(rb'href="[^"]*docs/', b'href="docs/', data)
        files[rel] = data
    return files


def _main_tree(tmp: Path) -> Path | None:
    """The tree this branch started from (``git merge-base HEAD main``: main's code before these
    changes, not the other branches merged into main since) unpacked with git archive, or None when
    there is no such commit or it holds this tree's fltune."""
    if shutil.which("git") is None:
        return None

    def git(*a):
        return subprocess.run(["git", "-C", str(ROOT), *a], capture_output=True, text=True)
    base = git("merge-base", "HEAD", "main")
    if base.returncode != 0:
        return None
    base = base.stdout.strip()
    if git("diff", "--quiet", base, "HEAD", "--", "fltune").returncode == 0 and \
            git("diff", "--quiet", "HEAD", "--", "fltune").returncode == 0:
        return None                                   # the base is this tree: nothing to compare
    dest = tmp / "main-tree"
    dest.mkdir()
    arch = subprocess.run(["git", "-C", str(ROOT), "archive", base, "fltune", "recipes", "docs"],
                          capture_output=True)
    if arch.returncode != 0:
        return None
    subprocess.run(["tar", "-x", "-C", str(dest)], input=arch.stdout, check=True)
    return dest


def test_tune_routes_write_the_same_files(tmp_path):
    runs = {"parallel": _tune(ROOT, tmp_path / "parallel", True),
            "serial": _tune(ROOT, tmp_path / "serial", False)}
    main = _main_tree(tmp_path)
    if main is not None:
        runs["main"] = _tune(main, tmp_path / "main", False)
    for name, r in runs.items():
        assert r.returncode in (0, 1), (name, r.stderr[-2000:])
    assert runs["parallel"].returncode == runs["serial"].returncode
    ref = _normalised(tmp_path / "serial")
    assert "verify/metrics.json" in ref and "verification.json" in ref and any(k.endswith(".png") for k in ref)
    summary = json.loads(ref["tune-summary.json"])
    assert summary["gain_comparison"]["fltune"]["verdict_nominal"]          # the second verify ran
    assert json.loads(ref["verify/metrics.json"])["sensitivity"]            # the sensitivity study ran
    for name in runs:
        if name == "serial":
            continue
        got = _normalised(tmp_path / name)
        assert sorted(got) == sorted(ref), name
        for rel in ref:
            assert got[rel] == ref[rel], (name, rel)          # PNGs byte for byte, JSON, YAML, HTML
    def table(name):
        return [ln.replace(str(tmp_path / name), "OUT") for ln in runs[name].stdout.splitlines()
                if not ln.lstrip().startswith("time ")]
    assert table("parallel") == table("serial") and len(table("serial")) > 20
    # the parallel route ran the other gains and half of the report beside the adopted verify
    err = runs["parallel"].stderr
    assert "design (other gains) done (" in err and "in parallel" in err and "tune: report done (" in err


def test_verify_simulates_each_distinct_task_once():
    from fltune.fileio import dump_json
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.stages.design import design_parameters
    from fltune.stages.verify import runner as R

    params = design_parameters(build_model(load_robot(RECIPE), 3), pid="keep")
    ran: list = []
    orig = R._run_tasks

    def spy(tasks, jobs, progress):
        ran.extend(tasks)
        return orig(tasks, jobs, progress)
    kw = dict(monte_carlo=2, sensitivity=True, time_scale=0.2, linear=False)
    R._run_tasks = spy
    try:
        every = R.run_verify(params, dedupe=False, **kw)
        n_every = len(ran)
        ran.clear()
        once = R.run_verify(params, **kw)
    finally:
        R._run_tasks = orig
    assert every.simulations == {"tasks": n_every, "simulated": n_every}
    assert once.simulations["tasks"] == n_every and once.simulations["simulated"] == len(ran) < n_every
    keys = [R.task_content_key(t) for t in ran]
    assert None not in keys and len(set(keys)) == len(keys)       # no (plant, controller, scenario) twice
    # the shared runs are the sensitivity sweep's ends (= robustness corners) and nominal points
    sens = [s for s in once.sensitivity]
    assert sens and all(len(s["values"]) >= 2 for s in sens)
    assert dump_json(once.to_dict()) == dump_json(every.to_dict())   # every number, every verdict


def test_content_key_separates_what_changes_the_run():
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.stages.design import design_parameters
    from fltune.stages.verify import scenarios as S
    from fltune.stages.verify.robustness import corner_perturbations
    from fltune.stages.verify.runner import SimTask, task_content_key

    robot = load_robot(RECIPE)
    params = design_parameters(build_model(robot, 3), pid="keep")
    spec = S.robustness_motion_spec(robot, params, hold_s=0.2, settle_s=0.1)
    c = corner_perturbations(robot)
    base = SimTask("robustness", spec.runs[0], spec, params, c[1], False)
    relabelled = SimTask("robustness", spec.runs[0], spec, params,
                         {**c[1], "kind": "sensitivity", "parameter": "x", "index": 7}, False)
    assert task_content_key(base) == task_content_key(relabelled)
    other_plant = SimTask("robustness", spec.runs[0], spec, params, c[2], False)
    assert task_content_key(base) != task_content_key(other_plant)
    other_gains = {**params, "vbpsmc": {**params["vbpsmc"], "kp": params["vbpsmc"]["kp"] * 1.01}}
    assert task_content_key(base) != task_content_key(
        SimTask("robustness", spec.runs[0], spec, other_gains, c[1], False))
    assert task_content_key(base) != task_content_key(
        SimTask("robustness", spec.runs[0], spec, params, c[1], False, tip_band_m=0.003))


def test_background_and_shared_map():
    import threading
    import time

    from fltune.cli.tune_parallel import Background, shared_map, single_threaded
    from fltune.errors import InputError

    assert Background(lambda a, b=0: a * b, 6, b=7).result() == 42
    bad = Background(lambda: (_ for _ in ()).throw(InputError("no", field="x")))
    with pytest.raises(InputError, match="no"):
        bad.result()
    ticks = []

    def slow_square(x):
        time.sleep(0.002)
        return x * x, os.getpid()
    out = shared_map(slow_square, list(range(40)), lambda n, label: ticks.append(n))
    assert [v for v, _ in out] == [x * x for x in range(40)] and sum(ticks) == 40
    # a thread pool in this process: a design (Clarabel's pool) is then not forked
    ev = threading.Event()
    th = threading.Thread(target=ev.wait)
    th.start()
    try:
        assert not single_threaded()
    finally:
        ev.set()
        th.join()
