"""Sweep points: the grid product of the axes, or latin-hypercube samples over their ranges.

Point order (the row order of the results): the grid is ``itertools.product`` of the axes in the
sweep file's order (the last axis varies fastest); latin-hypercube points come in the order
:class:`scipy.stats.qmc.LatinHypercube` draws them for the given seed.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

__all__ = ["sweep_points", "grid_points", "latin_hypercube_points"]


def grid_points(axes) -> list[dict[str, Any]]:
    """Every combination of the axes' values, ``{path: value}`` per point (last axis fastest)."""
    paths = [a.path for a in axes]
    return [dict(zip(paths, combo)) for combo in itertools.product(*[a.values for a in axes])]


def latin_hypercube_points(axes, samples: int, seed: int) -> list[dict[str, Any]]:
    """``samples`` latin-hypercube points (scipy.stats.qmc, seeded).

    A range axis ``[lo, hi]`` maps the unit coordinate u to ``lo + u (hi - lo)``; a list axis of k
    values picks value ``floor(u k)`` (each value gets ``samples / k`` points, stratified).

    Parameters
    ----------
    axes : list of Axis
    samples : int
        Number of points N.
    seed : int
        Seed of the hypercube (same seed, same points, on every machine).
    """
    from scipy.stats import qmc

    u = qmc.LatinHypercube(d=len(axes), rng=int(seed)).random(int(samples))
    out = []
    for row in u:
        pt = {}
        for a, x in zip(axes, row):
            if a.range is not None:
                lo, hi = a.range
                pt[a.path] = float(lo + float(x) * (hi - lo))
            else:
                k = len(a.values)
                pt[a.path] = a.values[min(k - 1, int(math.floor(float(x) * k)))]
        out.append(pt)
    return out


def sweep_points(spec) -> list[dict[str, Any]]:
    """The points of a :class:`~fltune.scale.sweep_file.SweepSpec`, in row order."""
    if spec.sampling is not None:
        return latin_hypercube_points(spec.axes, spec.sampling["samples"], spec.sampling["seed"])
    return grid_points(spec.axes)
