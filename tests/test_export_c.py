"""The C reference runtime, compiled for real (gcc/g++ strict warnings, sanitizers), against the Python
reference controllers (fltune.control) on closed-loop test vectors.

Reference: fltune.control (E3's Python controllers, an independent implementation of the same notes).
Tolerances:
- double: every output within 1e-9 relative of Python; values below 0.1 % of the column's full scale
  FS (max |value| over the run) are judged against 1e-3 FS, i.e. an absolute floor of 1e-12 FS.
  Observed: a few ulp, from the constants fltune_init precomputes (reciprocals of T, H + T and the
  saturation denominator, K_p + K_i T, the uniform table's increments) in place of the reference's
  divisions (|d tau| ~ (K_p + K_d/T) * 2e-16 ~ 3e-13 N m per ulp of the angle).
- float (fltune_real = float, inputs rounded to binary32): over 60 s at 1 kHz,
  |tau_C - tau_py| <= 16 (K_p + K_i T + K_d/T) eps32 max(1, max|theta|) N m: the input/state rounding
  (eps32 = 2^-24) amplified by the PID's high-frequency gain; proxy angle within 1/8 encoder count
  (2 pi/40000/8 rad: the binary32 band-pass coefficients give v_c ~3e-5 relative error, integrated
  over H by the proxy); no drift: the maximum error of the last 10 s <= 2x that of the first 10 s.
Budget: ~25 s of the export tests' 90 s (compilation ~0.3 s per configuration).
"""

from __future__ import annotations

import math
import os
import subprocess

import numpy as np
import pytest

from test_export_fixtures import GCC, GXX, compile_driver, fixture_params, rel_err, run_driver

pytestmark = pytest.mark.skipif(GCC is None or GXX is None,
                                reason="gcc/g++ not installed (CI installs them: .ci/run)")

FLOAT_COLS = ("torque_nm", "proxy_angle_rad", "proxy_velocity_rad_s", "sliding_velocity_rad_s",
              "coupling_error_rad", "integral_rad_s", "v_c_rad_s", "theta_d_compensated_rad",
              "torque_star_nm", "torque_vb_nm", "torque_gc_nm", "torque_unclamped_nm")
INT_COLS = ("saturated", "actuator_saturated", "fault", "fault_now")


def _export(params, tmp, *, controller="fl-vb-psmc", precision="float"):
    from fltune.stages.export import write_exports
    write_exports(params, tmp, formats=("c",), precision=precision, controller=controller)
    return tmp / "c"


def _vectors(params, tmp, *, controller="fl-vb-psmc", duration_s=60.0, plant="rigid", name="v.csv",
             faults=None):
    from fltune.stages.export.vectors import DEFAULT_FAULTS, make_test_vectors, render_csv
    vs = make_test_vectors(params, controller=controller, duration_s=duration_s, plant=plant,
                           faults=DEFAULT_FAULTS if faults is None else faults)
    path = tmp / name
    path.write_text(render_csv(vs))
    return path, vs


def _assert_double_equal(c, py, what=""):
    for col in FLOAT_COLS:
        fs = float(np.nanmax(np.abs(py[col][np.isfinite(py[col])]), initial=0.0))
        r = rel_err(c[col], py[col], floor=max(1e-3 * fs, 1e-300))
        k = int(np.argmax(r))
        assert r.max() <= 1e-9, f"{what} {col}: rel err {r.max():.3g} at row {k}: C {c[col][k]!r} " \
                                f"vs Python {py[col][k]!r}"
    for col in INT_COLS:
        bad = np.flatnonzero(c[col] != py[col])
        assert bad.size == 0, f"{what} {col} differs at rows {bad[:5]}"


@pytest.fixture(scope="module")
def long_run(tmp_path_factory):
    """60 s closed loop (rigid plant) of the designed fl-vb-psmc, with injected faults."""
    tmp = tmp_path_factory.mktemp("export_c")
    params = fixture_params()
    cdir = _export(params, tmp)
    vec, vs = _vectors(params, tmp)
    return tmp, params, cdir, vec, vs


def test_vectors_exercise_every_branch(long_run):
    """The vectors are worth comparing on: saturation, velocity bound, deflection, faults all occur."""
    _, params, _, _, vs = long_run
    c = vs.columns
    assert vs.n == 60000
    assert c["saturated"].sum() > 50
    V = params["vbpsmc"]["velocity_limit"]
    assert np.sum(np.abs(c["sliding_velocity_rad_s"]) == V) > 50
    assert np.nanmax(np.abs(c["theta_d_compensated_rad"] - c["theta_d_rad"])) > 5e-3
    assert np.nanmax(np.abs(c["v_c_rad_s"])) > 1e-3
    for bit in (1, 2, 4):
        assert np.any(c["fault_now"] & bit)


def test_double_runtime_equals_python(long_run):
    tmp, _, cdir, vec, _ = long_run
    exe = compile_driver(cdir, tmp / "drv_double", double=True)
    c = run_driver(exe, vec, tmp / "out_double.csv")
    from fltune.stages.export.vectors import read_csv
    py = read_csv(vec)[0]
    assert len(c["t_s"]) == len(py["t_s"]) == 60000
    _assert_double_equal(c, py, "double")


def test_float_runtime_within_tolerance_no_drift(long_run):
    tmp, params, cdir, vec, vs = long_run
    exe = compile_driver(cdir, tmp / "drv_float", double=False)
    c = run_driver(exe, vec, tmp / "out_float.csv")
    py = vs.columns
    T = 1.0 / params["sample_rate_hz"]
    g = params["vbpsmc"]
    eps32 = 2.0 ** -24
    th_max = max(1.0, float(np.nanmax(np.abs(py["theta_rad"][np.isfinite(py["theta_rad"])]))))
    tol_tau = 16 * (g["kp"] + g["ki"] * T + g["kd"] / T) * eps32 * th_max
    # proxy: dominated by the binary32 rounding of the band-pass coefficients (v_c error ~3e-5
    # relative) integrated over the manifold's time constant H; bound: 1/8 encoder count of the
    # rigid plant's 40000-count encoder, far below what the loop can see.
    tol_th = 2 * math.pi / 40000 / 8
    d_tau = np.abs(c["torque_nm"] - py["torque_nm"])
    d_thp = np.abs(c["proxy_angle_rad"] - py["proxy_angle_rad"])
    print(f"\nfloat runtime vs Python: max |dtau| {d_tau.max():.2g} N m (bound {tol_tau:.2g} N m), "
          f"max |dproxy| {d_thp.max():.2g} rad (bound {tol_th:.2g} rad)")   # docs/firmware-integration.md
    assert np.all(np.isfinite(c["torque_nm"]))
    assert d_tau.max() <= tol_tau, (d_tau.max(), tol_tau)
    assert d_thp.max() <= tol_th, (d_thp.max(), tol_th)
    n10 = int(round(10.0 / T))
    for d, floor in ((d_tau, 1e-6), (d_thp, 1e-9),
                     (np.abs(c["integral_rad_s"] - py["integral_rad_s"]), 1e-9)):
        assert d[-n10:].max() <= 2.0 * d[:n10].max() + floor  # no drift
    # the discrete flags agree except where float rounding crosses the F boundary
    assert np.mean(c["saturated"] != py["saturated"]) < 1e-3
    np.testing.assert_array_equal(c["fault"], py["fault"])


def test_compiles_as_cxx_and_matches(long_run):
    tmp, _, cdir, vec, _ = long_run
    compile_driver(cdir, tmp / "drv_cxx_f", double=False, cxx=True)
    exe = compile_driver(cdir, tmp / "drv_cxx_d", double=True, cxx=True)
    from fltune.stages.export.vectors import read_csv
    c = run_driver(exe, vec, tmp / "out_cxx.csv")
    _assert_double_equal(c, read_csv(vec)[0], "c++ double")


def test_sanitizers_clean(long_run):
    """AddressSanitizer + UBSan over the whole 60 s run (faults included), float and double."""
    tmp, _, cdir, vec, _ = long_run
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=1",
               UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1")
    for double in (False, True):
        exe = compile_driver(cdir, tmp / f"drv_san_{double}", double=double, opt="-O1",
                             extra=("-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
                                    "-fno-omit-frame-pointer"))
        res = subprocess.run([str(exe), str(vec), str(tmp / "out_san.csv")], capture_output=True,
                             text=True, env=env)
        assert res.returncode == 0 and "runtime error" not in res.stderr, res.stderr[-2000:]


@pytest.mark.parametrize("variant", ["vb-psmc-no-deflection", "psmc", "pd-sat", "pid"])
def test_variants_equal_python(tmp_path, variant):
    params = fixture_params()
    cdir = _export(params, tmp_path, controller=variant, precision="double")
    vec, _ = _vectors(params, tmp_path, controller=variant, duration_s=10.0)
    exe = compile_driver(cdir, tmp_path / "drv", double=True)
    from fltune.stages.export.vectors import read_csv
    _assert_double_equal(run_driver(exe, vec, tmp_path / "out.csv"), read_csv(vec)[0], variant)
    if variant == "pid":  # FLTUNE_INF literals in a strict float build
        compile_driver(cdir, tmp_path / "drv_f", double=False, extra=("-Wconversion",))


@pytest.mark.parametrize("kind", ["nonuniform-table", "first-order", "order2"])
def test_deflection_forms_and_cascade_equal_python(tmp_path, kind):
    """Binary-search table path, c cos(theta_d) form, and a 2-section band-pass cascade."""
    if kind == "nonuniform-table":
        params = fixture_params(table="nonuniform")
    elif kind == "first-order":
        params = fixture_params(deflection_mode="first-order")
    else:
        params = fixture_params(order=2)
    from fltune.stages.export import runtime_data
    data = runtime_data(params)
    assert data["deflection_table_uniform"] is (kind != "nonuniform-table")
    cdir = _export(params, tmp_path, precision="double")
    vec, _ = _vectors(params, tmp_path, duration_s=10.0)
    exe = compile_driver(cdir, tmp_path / "drv", double=True)
    from fltune.stages.export.vectors import read_csv
    _assert_double_equal(run_driver(exe, vec, tmp_path / "out.csv"), read_csv(vec)[0], kind)


def test_fault_leaves_state_untouched(tmp_path):
    """A NaN/inf angle sample changes nothing: the run with the faulted sample removed gives the same
    outputs afterwards (rows shift by one); the faulted output is finite and within the actuator limit."""
    from fltune.stages.export.vectors import make_test_vectors, read_csv, render_csv
    params = fixture_params()
    cdir = _export(params, tmp_path, precision="double")
    exe = compile_driver(cdir, tmp_path / "drv", double=True)
    vs = make_test_vectors(params, duration_s=3.0, plant="rigid", faults=())
    k = 1500
    for bad in (math.nan, math.inf, -math.inf):
        cols = {n: v.copy() for n, v in vs.columns.items()}
        ins = {n: np.insert(cols[n], k, cols[n][k]) for n in ("t_s", "theta_d_rad", "strain")}
        ins["theta_rad"] = np.insert(cols["theta_rad"], k, bad)
        n = len(ins["t_s"])
        faulted = dict(vs.columns)
        faulted.update(ins)
        for name in faulted:
            if name not in ins:
                faulted[name] = np.zeros(n)
        vs2 = type(vs)(columns=faulted, reset_theta_rad=vs.reset_theta_rad, controller=vs.controller,
                       plant=vs.plant, header=[])
        (tmp_path / "f.csv").write_text(render_csv(vs2))
        (tmp_path / "g.csv").write_text(render_csv(vs))
        cf = run_driver(exe, tmp_path / "f.csv", tmp_path / "fo.csv")
        cg = run_driver(exe, tmp_path / "g.csv", tmp_path / "go.csv")
        assert cf["fault_now"][k] == 1 and math.isfinite(cf["torque_nm"][k])
        assert abs(cf["torque_nm"][k]) <= params["actuator"]["peak_torque_nm"]
        # held output = gravity compensation at the last valid angle
        assert cf["torque_nm"][k] == pytest.approx(1.2 * math.cos(cols["theta_rad"][k - 1]), rel=1e-12)
        for col in ("torque_nm", "proxy_angle_rad", "integral_rad_s", "v_c_rad_s"):
            np.testing.assert_array_equal(cf[col][k + 1:], cg[col][k:], err_msg=col)
        np.testing.assert_array_equal(cf[col][:k], cg[col][:k])
    assert read_csv(tmp_path / "go.csv")[0]["fault"].max() == 0


def test_sim_plant_vectors_with_designed_params(tmp_path):
    """End to end with the real pipeline: recipe robot -> model -> design -> export -> C, on vectors from
    fltune.sim (reference loop). Skips only while a pipeline stage is not implemented."""
    try:
        from fltune.stages.design import design_parameters
        from fltune.model import build_model
        from fltune.robot import load_robot
        from pathlib import Path
        recipe = Path(__file__).resolve().parent.parent / "recipes" / "paper-al-beam.yaml"
        params = design_parameters(build_model(load_robot(recipe)))
    except NotImplementedError as exc:  # pragma: no cover - dependency in flight
        pytest.skip(f"design pipeline not available: {exc}")
    cdir = _export(params, tmp_path, precision="double")
    vec, vs = _vectors(params, tmp_path, duration_s=3.0, plant="sim",
                       faults=((1.0, "strain", math.nan), (1.5, "theta_rad", math.nan)))
    assert vs.plant.startswith("fltune.sim")
    exe = compile_driver(cdir, tmp_path / "drv", double=True)
    from fltune.stages.export.vectors import read_csv
    _assert_double_equal(run_driver(exe, vec, tmp_path / "out.csv"), read_csv(vec)[0], "designed")


@pytest.mark.parametrize("variant, faults", [
    ("fl-vb-psmc", ((2.0, "strain", 1e300), (3.0, "theta_d_rad", 3e6), (3.001, "strain", -2e7))),
    ("pid", ((2.0, "theta_d_rad", 1e300), (2.5, "theta_rad", 1e305), (3.0, "strain", 1e300))),
])
def test_huge_finite_inputs_agree_with_python(tmp_path, variant, faults):
    """Finite but absurd inputs leave the fast path: overflow to NUMERIC (pid: V = F = inf), a
    filter driven to 1e298 that stays on the checked path until it decays, all as in Python."""
    params = fixture_params()
    cdir = _export(params, tmp_path, controller=variant, precision="double")
    vec, vs = _vectors(params, tmp_path, controller=variant, duration_s=6.0, faults=faults)
    if variant == "pid":
        assert np.any(vs.columns["fault_now"] & 8)  # NUMERIC happened
    exe = compile_driver(cdir, tmp_path / "drv", double=True)
    from fltune.stages.export.vectors import read_csv
    _assert_double_equal(run_driver(exe, vec, tmp_path / "out.csv"), read_csv(vec)[0], variant)


def test_reset_with_non_finite_angle_changes_nothing(tmp_path):
    from test_export_fixtures import GCC, STRICT
    params = fixture_params()
    cdir = _export(params, tmp_path, precision="double")
    (tmp_path / "r.c").write_text("""
#include <stdio.h>
#include <math.h>
#include "fltune_controller.h"
int main(void)
{
    fltune_controller c;
    double thp, a;
    int k;
    fltune_init(&c, &FLTUNE_PARAMS);
    fltune_reset(&c, 0.3);
    for (k = 0; k < 200; ++k) {
        (void)fltune_step(&c, 0.5, 0.3 + 1e-4 * k, 1e-5);
    }
    thp = fltune_proxy_angle(&c);
    a = fltune_integral(&c);
    fltune_reset(&c, NAN);
    printf("%u %d %d\\n", fltune_fault_flags(&c), fltune_proxy_angle(&c) == thp, fltune_integral(&c) == a);
    fltune_reset(&c, 0.1);
    printf("%u %.17g\\n", fltune_fault_flags(&c), fltune_proxy_angle(&c));
    return 0;
}
""")
    exe = tmp_path / "r"
    res = subprocess.run([GCC, *STRICT, "-DFLTUNE_REAL_DOUBLE", "-DFLTUNE_ALLOW_UNVERIFIED", f"-I{cdir}",
                          str(tmp_path / "r.c"),
                          *map(str, sorted(cdir.glob("*.c"))), "-lm", "-o", str(exe)],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[0] == "16 1 1"  # FLTUNE_FAULT_RESET, proxy and integral untouched
    assert out[1] == "0 0.10000000000000001"  # a valid reset clears the flag
