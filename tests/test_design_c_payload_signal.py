"""Python vs C on the raw-signal path (offset, sign, K_s in the signal's unit) and fltune_set_payload,
double build, closed-loop test vectors, to 1e-9 relative (the tolerance of tests/test_export_c.py)."""

from __future__ import annotations

import numpy as np
import pytest

from test_export_fixtures import GCC, compile_driver, fixture_params, rel_err, run_driver

pytestmark = pytest.mark.skipif(GCC is None, reason="gcc not installed (CI installs it: .ci/run)")

COLS = ("torque_nm", "proxy_angle_rad", "v_c_rad_s", "theta_d_compensated_rad", "torque_star_nm")


def _params(mode: str):
    p = fixture_params(deflection_mode=mode)
    th = np.asarray(p["deflection"]["table"]["theta_rad"])
    ms = [0.0, 0.02, 0.05]
    p["deflection"]["payload_schedule"] = {
        "payload_kg": ms,
        "offset_rad": [(-(0.008 + 0.12 * m) * np.cos(th)).tolist() for m in ms],
        "coefficient_rad": [-(0.008 + 0.12 * m) for m in ms]}
    # counts of a 16-bit ADC behind a full bridge: 3.2768e6 counts per m/m, mid-scale offset, sign -1
    p["strain_feedback"].update({"signal_unit": "counts", "signal_per_strain": 3276800.0,
                                 "signal_offset": 32768.0, "signal_sign": -1})
    return p


@pytest.mark.parametrize("mode, payload", [("table", 0.037), ("table", 0.09), ("first-order", 0.011),
                                           ("table", None)])
def test_c_equals_python_with_raw_signal_and_payload(tmp_path, mode, payload):
    from fltune.stages.export import write_exports
    from fltune.stages.export.vectors import make_test_vectors, read_csv, render_csv
    p = _params(mode)
    write_exports(p, tmp_path, formats=("c",), precision="double")
    header = (tmp_path / "c" / "fltune_params.c").read_text()
    assert "32768" in header                       # the offset is exported
    vs = make_test_vectors(p, duration_s=8.0, plant="rigid", payload_kg=payload)
    vec = tmp_path / "v.csv"
    vec.write_text(render_csv(vs))
    py = read_csv(vec)[0]
    assert np.nanmax(np.abs(py["strain"][np.isfinite(py["strain"])])) > 30000   # raw counts
    exe = compile_driver(tmp_path / "c", tmp_path / "drv", double=True)
    c = run_driver(exe, vec, tmp_path / "out.csv")
    for col in COLS:
        fs = float(np.nanmax(np.abs(py[col][np.isfinite(py[col])]), initial=0.0))
        r = rel_err(c[col], py[col], floor=max(1e-3 * fs, 1e-300))
        assert r.max() <= 1e-9, (col, r.max())
    assert np.array_equal(c["fault"], py["fault"])
    # the payload moved the compensated reference off the nominal map (sanity of the test itself)
    if payload is not None:
        vs0 = make_test_vectors(p, duration_s=8.0, plant="rigid", payload_kg=None)
        d = np.nanmax(np.abs(vs0.columns["theta_d_compensated_rad"] - vs.columns["theta_d_compensated_rad"]))
        assert d > 1e-4
