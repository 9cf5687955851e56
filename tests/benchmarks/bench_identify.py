"""Opt-in benchmark: CLI start-up and ``fltune identify`` wall time.

Run: ``python -m pytest tests/benchmarks/bench_identify.py -s``. Prints figures; the asserts are
loose sanity bounds only (the machine may be shared).
"""

from __future__ import annotations

import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
RECIPE = REPO / "recipes" / "paper-al-beam.yaml"
REPEATS = 7


def _wall(cmd: list[str], repeats: int = REPEATS) -> tuple[float, float]:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times)


def _fltune() -> list[str]:
    exe = shutil.which("fltune")
    return [exe] if exe else [sys.executable, "-m", "fltune.cli.main"]


def test_startup_time():
    bare_med, bare_min = _wall([sys.executable, "-c", "pass"])
    help_med, help_min = _wall(_fltune() + ["--help"])
    ver_med, ver_min = _wall(_fltune() + ["--version"])
    print(f"\npython -c pass   median {bare_med * 1e3:7.1f} ms  min {bare_min * 1e3:7.1f} ms")
    print(f"fltune --help    median {help_med * 1e3:7.1f} ms  min {help_min * 1e3:7.1f} ms "
          f"(+{(help_min - bare_min) * 1e3:.1f} ms over bare python)")
    print(f"fltune --version median {ver_med * 1e3:7.1f} ms  min {ver_min * 1e3:7.1f} ms")
    assert help_min < bare_min + 1.0


def test_identify_wall_time(tmp_path):
    for n in (3, 10):
        med, mn = _wall(_fltune() + ["identify", str(RECIPE), "--modes", str(n), "-o",
                                     str(tmp_path / f"m{n}.yaml")], repeats=5)
        print(f"\nfltune identify paper-al-beam --modes {n:2d}: median {med:.3f} s  min {mn:.3f} s")
    # in-process (no interpreter/import start-up): build_model alone
    from fltune.model import build_model
    from fltune.robot import load_robot
    robot = load_robot(RECIPE)
    build_model(robot, 3)
    for n in (3, 10):
        t0 = time.perf_counter()
        for _ in range(5):
            build_model(robot, n)
        print(f"build_model(n_modes={n:2d}) in-process: {(time.perf_counter() - t0) / 5 * 1e3:.1f} ms")
