"""Benchmark of the C reference runtime: instructions per ``fltune_step`` (valgrind callgrind, -O2, float
and double) over a 60 s closed-loop run at 1 kHz, and the controller state size (sizeof).

Two measurements per precision, which must agree:
- callgrind's inclusive count of ``fltune_step`` (its own code plus cos/cosf in libm) / number of calls;
- total instructions of the driver minus those of the same driver with ``--skip`` (parses and prints
  identically, no step), / number of steps.

Target: <= 200 instructions per step for float. Run: ``python -m pytest tests/benchmarks/bench_export_c.py -s``
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from test_export_fixtures import compile_driver, fixture_params  # noqa: E402

VALGRIND = shutil.which("valgrind")
ANNOTATE = shutil.which("callgrind_annotate")


def _callgrind(cmd, out: Path) -> int:
    subprocess.run([VALGRIND, "--tool=callgrind", f"--callgrind-out-file={out}", *map(str, cmd)],
                   check=True, capture_output=True)
    text = out.read_text()
    m = re.search(r"^summary:\s+(\d+)", text, re.M) or re.search(r"^totals:\s+(\d+)", text, re.M)
    return int(m.group(1))


def _inclusive(out: Path, fn: str) -> int:
    res = subprocess.run([ANNOTATE, "--inclusive=yes", str(out)], check=True, capture_output=True,
                         text=True).stdout
    for line in res.splitlines():  # e.g. "2,526,695 (0.52%)  => .../fltune_controller.c:fltune_step (60,000x)"
        m = re.match(r"\s*([\d,]+)\s.*=>\s\S*:" + fn + r"\s", line)
        if m:
            return int(m.group(1).replace(",", ""))
    raise AssertionError(f"{fn} not found in callgrind_annotate output:\n{res[:3000]}")


@pytest.mark.skipif(VALGRIND is None or ANNOTATE is None or shutil.which("gcc") is None,
                    reason="valgrind/callgrind_annotate/gcc not installed")
@pytest.mark.parametrize("params_kind", ["fixture", "designed"])
def test_instructions_per_step(tmp_path, params_kind):
    from fltune.export import write_exports
    from fltune.export.vectors import make_test_vectors, render_csv
    if params_kind == "fixture":
        params = fixture_params()
    else:
        from fltune.design import design_parameters
        from fltune.model import build_model
        from fltune.robot import load_robot
        root = Path(__file__).resolve().parents[2]
        params = design_parameters(build_model(load_robot(root / "recipes" / "paper-al-beam.yaml")))
    write_exports(params, tmp_path, formats=("c",))
    vs = make_test_vectors(params, duration_s=60.0, plant="rigid")
    vec = tmp_path / "v.csv"
    vec.write_text(render_csv(vs))
    n = vs.n
    print(f"\n[{params_kind}] {n} steps (60 s at 1 kHz), rigid-plant closed-loop vectors, gcc -O2")
    figures = {}
    for double in (False, True):
        prec = "double" if double else "float"
        exe = compile_driver(tmp_path / "c", tmp_path / f"drv_{prec}", double=double, opt="-O2",
                             extra=("-g",))
        size_c, size_p = map(int, subprocess.run([str(exe), "--sizeof"], check=True, capture_output=True,
                                                 text=True).stdout.split())
        out = tmp_path / f"cg_{prec}.out"
        total = _callgrind([exe, vec, tmp_path / "o.csv", "--quiet"], out)
        incl = _inclusive(out, "fltune_step")
        base = _callgrind([exe, vec, tmp_path / "o.csv", "--skip", "--quiet"],
                          tmp_path / f"cg_{prec}_skip.out")
        per_incl = incl / n
        per_diff = (total - base) / n
        figures[prec] = per_incl
        print(f"  {prec:6s}: fltune_step {per_incl:7.1f} instr/step (callgrind inclusive), "
              f"{per_diff:7.1f} instr/step (run - baseline); sizeof(fltune_controller) = {size_c} B, "
              f"sizeof(fltune_params) = {size_p} B")
    assert figures["float"] <= 200.0, f"float step {figures['float']:.1f} > 200 instructions"
