"""Property-based fuzzing of the log reader and the fits: never a traceback, only InputError.
Budget ~5 s."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fltune.errors import InputError
from fltune.ident.logs import read_motor_log, read_strain_log
from fltune.ident.modal_fit import fit_modes

cells = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.sampled_from(["", " ", "nan", "inf", "1e400", "abc", "1,2", "\"3\"", "0x10", "--1", "µ"]),
)
headers = st.lists(st.sampled_from(["time", "strain", "angle", "torque", "current", "x", "Time ",
                                    ""]), min_size=0, max_size=5)


@settings(max_examples=60)
@given(header=headers, rows=st.lists(st.lists(cells, min_size=0, max_size=5), max_size=30))
def test_reader_never_raises_anything_but_input_error(tmp_path_factory, header, rows):
    p = tmp_path_factory.mktemp("fz") / "log.csv"
    p.write_text(",".join(header) + "\n" + "\n".join(",".join(r) for r in rows) + "\n",
                 encoding="utf-8")
    for reader in (read_strain_log, read_motor_log):
        try:
            reader(p)
        except InputError as exc:
            assert "\n" not in str(exc)


@settings(max_examples=25)
@given(n=st.integers(100, 600), seed=st.integers(0, 10**6),
       kind=st.sampled_from(["noise", "steps", "spikes", "sine", "ramp"]))
def test_fit_modes_only_input_error_on_odd_signals(n, seed, kind):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 500.0
    y = {"noise": rng.standard_normal(n),
         "steps": np.repeat(rng.standard_normal(n // 10 + 1), 10)[:n],
         "spikes": (rng.random(n) > 0.97) * 1.0,
         "sine": np.sin(2 * np.pi * rng.uniform(1, 200) * t),
         "ramp": t * rng.uniform(-1, 1)}[kind]
    try:
        fit = fit_modes(t, y)
    except InputError as exc:
        assert "\n" not in str(exc)
    else:
        assert all(np.isfinite(m.frequency_hz) and m.damping_ratio > 0 for m in fit.modes)
