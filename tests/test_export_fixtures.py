"""Shared helpers of the export tests (no tests here): a hand-written PARAMS dict with every contract key,
C compilation of an export directory with the test driver (tests/c/driver.c), CSV comparison."""

from __future__ import annotations

import math
import shutil
import subprocess
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DRIVER = HERE / "c" / "driver.c"
GCC = shutil.which("gcc")
GXX = shutil.which("g++")
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
STRICT_CXX = ["-x", "c++", "-std=c++11", "-Wall", "-Wextra", "-Werror", "-pedantic"]


def fixture_params(*, order: int = 1, table: str = "uniform", deflection_mode: str = "table") -> dict:
    """A design parameter set (schema fltune-params/1) with every contract key, written by hand.

    Band-pass from scipy.signal.butter directly (the notes' definition); deflection table of a
    cantilever-like offset map ``-c cos(theta) - c3 cos(theta)^3``.
    """
    import scipy.signal as ss
    fs = 1000.0
    lo, hi = 2.5, 12.0
    sos = ss.butter(order, [lo, hi], "bandpass", fs=fs, output="sos")
    if table == "uniform":
        th = np.linspace(-math.pi / 2, math.pi / 2, 37)
    else:  # non-uniform grid: denser near the horizontal
        th = np.sort(np.r_[np.linspace(-1.5, 1.5, 20), 0.05, -0.03, 0.6])
    off = -0.012 * np.cos(th) - 0.0005 * np.cos(th) ** 3
    return {
        "schema": "fltune-params/1", "fltune_version": "0.1.0", "input_hash": "0123456789abcdef",
        "sample_rate_hz": fs,
        "filter": {"low_hz": lo, "high_hz": hi, "center_hz": math.sqrt(lo * hi), "order": 2 * order,
                   "sos": sos.tolist()},
        "strain_feedback": {"gain": -450.0, "small_gain_bound": 900.0, "certified": False,
                            "damping_ratio": 0.2, "damping_ratio_open": 0.01},
        "vbpsmc": {"kp": 30.0, "ki": 20.0, "kd": 1.5, "torque_limit": 2.0, "velocity_limit": 1.5,
                   "time_constant": 0.05},
        "deflection": {"mode": deflection_mode, "coefficient_rad": -0.0125,
                       "table": {"theta_rad": th.tolist(), "offset_rad": off.tolist()}},
        "gravity_compensation_nm": 1.2, "actuator": {"peak_torque_nm": 3.0},
        "model": {},
    }


def compile_driver(cdir: Path, exe: Path, *, double: bool, cxx: bool = False, opt: str = "-O2",
                   extra: tuple[str, ...] = (), allow_unverified: bool = True) -> Path:
    """Compile every .c file of an export directory + the driver with strict warnings.

    The fixture sets are exported without a verification record (FLTUNE_VERIFIED 0), so the build
    defines FLTUNE_ALLOW_UNVERIFIED unless ``allow_unverified`` is False.
    """
    flags = ["-DFLTUNE_REAL_DOUBLE"] if double else ["-DFLTUNE_REAL_FLOAT", "-Wdouble-promotion"]
    if allow_unverified:
        flags.append("-DFLTUNE_ALLOW_UNVERIFIED")
    if cxx:
        cmd = [GXX, *STRICT_CXX, opt, *flags, *extra, f"-I{cdir}",
               *map(str, sorted(cdir.glob("*.c"))), str(DRIVER), "-lm", "-o", str(exe)]
    else:
        cmd = [GCC, *STRICT, opt, *flags, *extra, f"-I{cdir}",
               *map(str, sorted(cdir.glob("*.c"))), str(DRIVER), "-lm", "-o", str(exe)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, f"compile failed: {' '.join(cmd)}\n{res.stderr}"
    assert res.stderr == "", res.stderr  # not even a note
    return exe


def run_driver(exe: Path, vectors: Path, out: Path, env=None) -> dict:
    from fltune.stages.export.vectors import read_csv
    res = subprocess.run([str(exe), str(vectors), str(out)], capture_output=True, text=True, env=env)
    assert res.returncode == 0, res.stderr
    return read_csv(out)[0]


def rel_err(c: np.ndarray, py: np.ndarray, floor: float) -> np.ndarray:
    """|c - py| / max(|py|, floor), NaN == NaN counted as 0, NaN vs number as inf."""
    both = np.isnan(c) & np.isnan(py)
    one = np.isnan(c) ^ np.isnan(py)
    d = np.where(both, 0.0, np.abs(np.nan_to_num(c) - np.nan_to_num(py)))
    d = np.where(one, np.inf, d)
    return d / np.maximum(np.abs(np.nan_to_num(py)), floor)
