"""Every design plot: the file exists and is a PNG, each axes has labelled axes with units, the figure
has a caption, the Bode phase is wrapped, the damping sweep runs past the binding limit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def result():
    from fltune.stages.design import design
    from fltune.model import load_model
    return design(load_model(ROOT / "recipes" / "paper-al-beam.yaml"), payload_points=3, circle=False,
                  sweep_points=40)


def test_every_plot_file_exists_with_labelled_axes(result, tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from fltune.design_plots import PLOTS, design_figures, write_design_plots

    paths = write_design_plots(result, tmp_path)
    assert sorted(p.name for p in paths) == sorted(PLOTS)
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000
    for name, fig in design_figures(result).items():
        for ax in fig.axes:
            assert ax.get_ylabel().strip(), (name, "y label")
            assert "(" in ax.get_ylabel(), (name, "y unit")
            if ax.get_xlabel() or ax is fig.axes[-1]:
                assert "(" in ax.get_xlabel(), (name, "x unit")
        assert any(len(t.get_text()) > 40 for t in fig.texts), (name, "caption")
        plt.close(fig)


def test_bode_phase_is_wrapped_and_marks_both_payloads(result):
    import matplotlib.pyplot as plt
    from fltune.design_plots import strain_loop_bode
    fig = strain_loop_bode(result)
    ph = np.concatenate([ln.get_ydata() for ln in fig.axes[1].get_lines() if len(ln.get_ydata()) > 10])
    assert ph.min() >= -180.0 - 1e-9 and ph.max() <= 180.0 + 1e-9
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("nominal payload 0.02 kg" in s for s in labels) and any("worst payload 0 kg" in s for s in labels)
    assert all("GM" in s and "PM" in s for s in labels)
    plt.close(fig)


def test_damping_plot_runs_past_the_binding_limit(result):
    import matplotlib.pyplot as plt
    from fltune.design_plots import damping_vs_gain
    fig = damping_vs_gain(result)
    ax = fig.axes[0]
    xs = ax.get_lines()[0].get_xdata()
    kf = abs(result.params["strain_feedback"]["feasible_max_gain"])
    assert xs.max() > 1.5 * kf
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(s.startswith("binding limit: phase margin") for s in labels)
    assert any(s.startswith("robot file K_s = 3500") for s in labels)
    plt.close(fig)


def test_png_bytes_for_reports(result):
    from fltune.design_plots import design_plot_pngs
    pngs = design_plot_pngs(result, dpi=40)
    assert set(pngs) >= {"bode.png", "nyquist.png", "root_locus.png", "damping_vs_gain.png",
                         "joint_sensitivity.png"}
    assert all(v[:4] == b"\x89PNG" for v in pngs.values())
