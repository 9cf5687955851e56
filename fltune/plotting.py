"""PNG output of matplotlib figures, shared by design, identification and verify plots.

The figure is rendered in memory (no ``Software`` metadata, no timestamp: same figure, same bytes),
closed, and written with :func:`fltune.fileio.atomic_write_bytes`, so no half-written file is left
behind. matplotlib is imported inside the functions only (``fltune --help`` stays fast).
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["png_bytes", "save_png"]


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
