"""The report's min/max decimation (fltune.stages.verify.report_plots.decimate): the figures differ from
the full series only by dropped samples, and every trace keeps its extremes exactly."""

import numpy as np
import pytest

from fltune.stages.verify.report_plots import MAX_POINTS, decimate, decimate_reference


def _series(rng, n, kind):
    t = np.arange(n) * 1e-3
    y = np.cumsum(rng.normal(size=n)) + 5 * np.sin(2 * np.pi * 7.3 * t)
    if kind == "spike":             # a one-sample peak in the middle of a bucket
        y[n // 3 + 1] = 1e3
        y[2 * n // 3 + 2] = -1e3
    elif kind == "nan":             # NaN runs (a bucket with no finite value keeps its first sample)
        y[100:400] = np.nan
        y[rng.integers(0, n, 50)] = np.nan
    elif kind == "inf":
        y[rng.integers(0, n, 7)] = np.inf
        y[rng.integers(0, n, 7)] = -np.inf
        y[500:520] = np.nan
    elif kind == "flat":            # ties: the first minimum and the first maximum are kept
        y = np.round(y / 4) * 4
    return t, y


@pytest.mark.parametrize("n", [2001, 10001, 17537, 60001])
@pytest.mark.parametrize("kind", ["plain", "spike", "nan", "inf", "flat"])
def test_decimate_keeps_the_same_samples_as_the_loop(n, kind):
    t, y = _series(np.random.default_rng(n), n, kind)
    for m in (MAX_POINTS, MAX_POINTS // 3, 7):
        ta, ya = decimate(t, y, m)
        tb, yb = decimate_reference(t, y, m)
        np.testing.assert_array_equal(ta, tb)
        np.testing.assert_array_equal(ya, yb)


@pytest.mark.parametrize("kind", ["plain", "spike", "nan", "inf"])
def test_decimated_trace_keeps_min_and_max_exactly(kind):
    t, y = _series(np.random.default_rng(3), 20001, kind)
    td, yd = decimate(t, y)
    assert td.size <= MAX_POINTS + 1 and np.all(np.diff(td) > 0)        # time order, no repeats
    assert np.nanmax(yd) == np.nanmax(y) and np.nanmin(yd) == np.nanmin(y)
    # every kept sample is a sample of the series (t and y together)
    k = np.searchsorted(t, td)
    np.testing.assert_array_equal(t[k], td)
    np.testing.assert_array_equal(y[k], yd)
    # each bucket's own extremes survive: the max over any window of the original is attained
    edges = np.linspace(0, t.size, MAX_POINTS // 2 + 1).astype(int)
    for a, b in zip(edges[:-1:97], edges[1::97]):
        seg = y[a:b]
        if np.any(np.isfinite(seg)):
            inside = (td >= t[a]) & (td <= t[b - 1])
            assert np.nanmax(yd[inside]) == np.nanmax(seg) and np.nanmin(yd[inside]) == np.nanmin(seg)


def test_short_series_unchanged():
    t = np.linspace(0, 1, 50)
    y = t ** 2
    td, yd = decimate(t, y)
    np.testing.assert_array_equal(td, t)
    np.testing.assert_array_equal(yd, y)
