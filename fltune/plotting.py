"""Shared plot style and PNG output of matplotlib figures (design, identification and verify plots).

The figure is rendered in memory (no ``Software`` metadata, no timestamp: same figure, same bytes),
closed, and written with :func:`fltune.fileio.atomic_write_bytes`, so no half-written file is left
behind. matplotlib is imported inside the functions only (``fltune --help`` stays fast).

Style (one place): :data:`CONTROLLER_LABELS` maps the controller ids of verify's runs to the names a
report shows; the designed controller (:data:`DESIGNED`) has a colour no other line uses
(:data:`DESIGNED_COLOR`), a heavier line and the top z-order; baselines are lighter and thinner
(:func:`controller_style`); :func:`draw_order` puts the designed controller last. Limits of checks are
drawn in :data:`LIMIT_COLOR`.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["png_bytes", "save_png", "CONTROLLER_LABELS", "DESIGNED", "DESIGNED_COLOR", "LIMIT_COLOR",
           "controller_label", "controller_style", "draw_order"]

#: the designed controller's id (verify's runs)
DESIGNED = "fl-vb-psmc"
#: colour reserved for the designed controller (no baseline, limit or shading uses it)
DESIGNED_COLOR = "#0033cc"
#: colour of every check limit drawn on a plot
LIMIT_COLOR = "#b00000"

#: controller id -> the name a report shows (one mapping, used by every legend and table)
CONTROLLER_LABELS = {
    "fl-vb-psmc": "FL-VB-PSMC (designed)",
    "vb-psmc-no-deflection": "VB-PSMC without deflection compensation",
    "vb-psmc": "VB-PSMC",
    "psmc": "PSMC",
    "pd-sat": "PD, torque-limited",
    "pid": "PID",
    "fl-vb-psmc-high-v": "FL-VB-PSMC at a higher V",
}

#: baseline colours: light, none near DESIGNED_COLOR
_BASELINE_COLORS = {"vb-psmc-no-deflection": "#6fbf73", "vb-psmc": "#f0a04b", "psmc": "#b39ddb",
                    "pd-sat": "#e57373", "pid": "#9e9e9e", "fl-vb-psmc-high-v": "#c9a227"}


def controller_label(key: str) -> str:
    """The readable name of a controller id (the id itself when unknown).

    Examples
    --------
    >>> controller_label("pd-sat")
    'PD, torque-limited'
    """
    return CONTROLLER_LABELS.get(key, key)


def controller_style(key: str) -> dict:
    """matplotlib line keywords for a controller: the designed one in :data:`DESIGNED_COLOR`, width 2,
    z-order 10; a baseline lighter (alpha 0.85), width 1.1, z-order 2.

    Examples
    --------
    >>> controller_style("fl-vb-psmc")["zorder"] > controller_style("psmc")["zorder"]
    True
    """
    if key == DESIGNED:
        return {"color": DESIGNED_COLOR, "lw": 2.0, "alpha": 1.0, "zorder": 10,
                "label": controller_label(key)}
    return {"color": _BASELINE_COLORS.get(key, "#9e9e9e"), "lw": 1.1, "alpha": 0.85, "zorder": 2,
            "label": controller_label(key)}


def draw_order(keys) -> list:
    """``keys`` with the designed controller moved last (drawn on top).

    Examples
    --------
    >>> draw_order(["fl-vb-psmc", "psmc", "pd-sat"])
    ['psmc', 'pd-sat', 'fl-vb-psmc']
    """
    keys = list(keys)
    return [k for k in keys if k != DESIGNED] + [k for k in keys if k == DESIGNED]


def png_bytes(fig, dpi: float = 110) -> bytes:
    """PNG bytes of ``fig`` (deterministic: no metadata timestamp); the figure is closed.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        Figure to render (any backend; callers select Agg).
    dpi : float
        Resolution, dots per inch.

    Returns
    -------
    bytes
    """
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    finally:
        plt.close(fig)
    return buf.getvalue()


def save_png(fig, path, dpi: float = 110) -> Path:
    """Render ``fig`` with :func:`png_bytes` and write it atomically to ``path``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        Figure to save; closed afterwards.
    path : str or Path
        Output file.
    dpi : float
        Resolution, dots per inch.

    Returns
    -------
    Path
        ``path`` as a :class:`pathlib.Path`.
    """
    from fltune.fileio import atomic_write_bytes

    p = Path(path)
    atomic_write_bytes(p, png_bytes(fig, dpi))
    return p
