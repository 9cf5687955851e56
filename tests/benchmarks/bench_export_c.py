"""Benchmark of the C reference runtime: instructions per ``fltune_step`` (valgrind callgrind, -O2, float
and double) over a 60 s closed-loop run at 1 kHz, and the controller state size (sizeof).

Two measurements per precision, which must agree:
- callgrind's inclusive count of ``fltune_step`` (its own code plus cos/cosf in libm) / number of calls;
- total instructions of the driver minus those of the same driver with ``--skip`` (parses and prints
  identically, no step), / number of steps.

Target: <= 150 instructions per step for float on the paper recipe's design (issue 16; 200 before). Printed
beside a baseline from the same run: a PID plus one and two biquads written by hand (tests/c/hand_pid_biquad.c,
no safety tests, no deflection map, no gravity term), and the extra cost of each option of the runtime
(filtered derivative, payload schedule, strain signal offset and sign) against the same design without it.
Run: ``python -m pytest tests/benchmarks/bench_export_c.py -s``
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
    from fltune.stages.export import write_exports
    from fltune.stages.export.vectors import make_test_vectors, render_csv
    if params_kind == "fixture":
        params = fixture_params()
    else:
        from fltune.stages.design import design_parameters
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
    base = _hand_baseline(tmp_path, vec, n)
    print(f"  baseline (same run): hand PID + 1 biquad {base[1]:.1f}, hand PID + 2 biquads {base[2]:.1f} "
          f"instr/step (issue 16 quotes 49 and 75); fltune_step float = {figures['float'] / base[1]:.2f}x "
          f"the hand PID + 1 biquad")
    limit = 150.0 if params_kind == "designed" else 160.0
    assert figures["float"] <= limit, f"float step {figures['float']:.1f} > {limit:.0f} instructions"


def _float_step_cost(tmp_path, params, tag: str, vec: Path, n: int) -> float:
    """Instructions per float fltune_step (callgrind inclusive) of one parameter set on the vectors."""
    from fltune.stages.export import write_exports
    d = tmp_path / tag
    write_exports(params, d, formats=("c",))
    exe = compile_driver(d / "c", d / "drv", double=False, opt="-O2", extra=("-g",))
    out = d / "cg.out"
    _callgrind([exe, vec, d / "o.csv", "--quiet"], out)
    return _inclusive(out, "fltune_step") / n


def _hand_baseline(tmp_path, vec: Path, n: int) -> dict:
    """Instructions per step of the hand-written PID + 1 / 2 biquads (callgrind inclusive of hand_step)."""
    from test_export_fixtures import GCC
    src = Path(__file__).resolve().parent.parent / "c" / "hand_pid_biquad.c"
    exe = tmp_path / "hand"
    subprocess.run([GCC, "-std=c99", "-O2", "-g", "-Wall", "-Wextra", "-Werror", "-pedantic", str(src), "-o",
                    str(exe)], check=True, capture_output=True)
    out = {}
    for nb in (1, 2):
        cg = tmp_path / f"hand{nb}.out"
        _callgrind([exe, vec, nb], cg)
        out[nb] = _inclusive(cg, "hand_step") / n
    return out


@pytest.mark.skipif(VALGRIND is None or ANNOTATE is None or shutil.which("gcc") is None,
                    reason="valgrind/callgrind_annotate/gcc not installed")
def test_option_costs(tmp_path):
    """Extra instructions per float step of each runtime option, on the paper recipe's design."""
    import copy

    from fltune.stages.design import design_parameters
    from fltune.stages.export.vectors import make_test_vectors, render_csv
    from fltune.model import build_model
    from fltune.robot import load_robot
    root = Path(__file__).resolve().parents[2]
    params = design_parameters(build_model(load_robot(root / "recipes" / "paper-al-beam.yaml")))
    vs = make_test_vectors(params, duration_s=20.0, plant="rigid")
    vec = tmp_path / "v.csv"
    vec.write_text(render_csv(vs))
    n = vs.n
    plain = copy.deepcopy(params)
    plain["deflection"].pop("payload_schedule", None)
    sf = plain["strain_feedback"]
    sf.update(signal_offset=0.0, signal_sign=1.0)
    plain.pop("derivative_filter", None)
    variants = {"designed (as exported)": params, "no options": plain}
    v = copy.deepcopy(plain)
    v["derivative_filter"] = {"cutoff_hz": 200.0}
    variants["+ derivative filter (200 Hz)"] = v
    v = copy.deepcopy(plain)
    if "payload_schedule" in params["deflection"]:
        v["deflection"]["payload_schedule"] = params["deflection"]["payload_schedule"]
        variants["+ payload schedule"] = v
    v = copy.deepcopy(plain)
    v["strain_feedback"].update(signal_offset=1.5e-4, signal_sign=-1.0)
    variants["+ signal offset and sign"] = v
    v = copy.deepcopy(plain)
    v["deflection"]["mode"] = "first-order"
    variants["first-order deflection (general path)"] = v
    costs = {k: _float_step_cost(tmp_path, p, f"v{i}", vec, n) for i, (k, p) in enumerate(variants.items())}
    ref = costs["no options"]
    print(f"\n[options] paper-al-beam design, float, gcc -O2, {n} steps; extra cost against 'no options':")
    for k, c in costs.items():
        print(f"  {k:40s} {c:7.1f} instr/step ({c - ref:+6.1f})")
    assert costs["designed (as exported)"] <= 150.0
