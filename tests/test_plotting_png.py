"""fltune.plotting: deterministic PNG bytes, atomic write, figure closed. Budget: < 3 s."""

import pytest


def _fig():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1])
    return plt, fig


def test_png_bytes_deterministic_and_closes_figure():
    pytest.importorskip("matplotlib")
    from fltune.plotting import png_bytes
    plt, a = _fig()
    _, b = _fig()
    ba, bb = png_bytes(a, dpi=50), png_bytes(b, dpi=50)
    assert ba[:8] == b"\x89PNG\r\n\x1a\n" and ba == bb
    assert not plt.fignum_exists(a.number) and not plt.fignum_exists(b.number)


def test_save_png_writes_only_the_file(tmp_path):
    pytest.importorskip("matplotlib")
    from fltune.plotting import save_png
    _, fig = _fig()
    p = save_png(fig, tmp_path / "x.png", dpi=50)
    assert p == tmp_path / "x.png" and p.read_bytes()[:4] == b"\x89PNG"
    assert [q.name for q in tmp_path.iterdir()] == ["x.png"]
