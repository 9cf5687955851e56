"""The design steps, each reported as it starts and ends (the progress hook of ``design(progress=...)``).

:func:`reported_steps` wraps the step module :mod:`fltune.stages.design.steps` so that every named step
(:data:`STEP_LABELS`, the order of docs/design.md) runs inside ``progress.step(label)``; the
pipeline's code is unchanged. ``progress`` is any object with a ``step(name)`` context manager
(``fltune.cli.progress.StepProgress``); when it also has ``detail(text)``, each step's result is
described in one short line (the CLI prints it with ``-v``).
"""

from __future__ import annotations

import functools
import math

__all__ = ["STEP_LABELS", "reported_steps", "describe"]

#: step function of fltune.stages.design.steps -> the label printed (in pipeline order)
STEP_LABELS = {
    "payload_set": "payload set",
    "joint_gains": "joint gains",
    "modes": "modes",
    "band": "band-pass",
    "strain_loops": "strain loops",
    "certificates": "certificates",
    "strain_gain": "strain gain K_s",
    "margins": "margins",
    "deflection_map": "deflection map",
}


class _Reported:
    """Attribute access to ``module``; the functions named in STEP_LABELS are wrapped in a step."""

    def __init__(self, module, progress):
        self._module = module
        self._progress = progress

    def __getattr__(self, name):
        fn = getattr(self._module, name)
        label = STEP_LABELS.get(name)
        if label is None or not callable(fn):
            return fn

        @functools.wraps(fn)
        def run(*args, **kwargs):
            with self._progress.step(label):
                out = fn(*args, **kwargs)
                if hasattr(self._progress, "detail"):
                    text = describe(name, out)
                    if text:
                        self._progress.detail(text)
            return out
        return run


def reported_steps(module, progress):
    """``module`` itself when ``progress`` is None, else a view whose step functions report."""
    return module if progress is None else _Reported(module, progress)


def describe(name: str, result) -> str:
    """One line on a step's result (units in the text); '' when there is nothing short to say."""
    try:
        if name == "payload_set":
            m = result.masses
            return f"{len(m)} payload(s), {min(m):.3g}..{max(m):.3g} kg"
        if name == "joint_gains":
            return f"kp {result.kp:.4g}, ki {result.ki:.4g}, kd {result.kd:.4g} ({result.mode})"
        if name == "modes":
            f = result.f1_hz
            return f"first joint-controlled mode {min(f):.4g}..{max(f):.4g} Hz"
        if name == "band":
            bp = result.bp
            return f"centre {bp.center_hz:.4g} Hz, edges {bp.low_hz:.4g}..{bp.high_hz:.4g} Hz"
        if name == "certificates":
            return f"small-gain bound |K_s| < {result.bound:.4g}"
        if name == "strain_gain":
            return f"K_s {result.gain:.4g} ({result.source})"
        if name == "margins":
            gm, pm = result.nominal.get("gm_upper_db"), result.nominal.get("pm_deg")
            if gm is not None and pm is not None and math.isfinite(pm):
                return f"joint loop GM {gm:.3g} dB, PM {pm:.3g} deg (nominal payload)"
    except (AttributeError, TypeError, ValueError):
        return ""
    return ""
