"""Strain band-pass: a cascade of biquads with the state machine of ``scipy.signal.sosfilt``.

Coefficients in scipy's second-order-section order, one row per stage ``[b0, b1, b2, 1, a1, a2]``
(``H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)``), realised in transposed direct form II
exactly as scipy's ``sosfilt`` does, per stage and sample (``x`` the stage input, ``y`` its output)::

    y  = b0*x + z0
    z0 = b1*x - a1*y + z1
    z1 = b2*x - a2*y

Stages run in row order; the output of one is the input of the next. States start at zero.
(CMSIS-DSP ``arm_biquad_cascade_df2T_f32`` uses the same recursion with ``a1, a2`` negated in storage.)
"""

from __future__ import annotations

__all__ = ["BiquadCascade"]


class BiquadCascade:
    """Streaming biquad cascade (DF2T), sample by sample equal to ``scipy.signal.sosfilt``.

    Parameters
    ----------
    sos : array_like, shape (n, 6)
        Rows ``[b0, b1, b2, 1, a1, a2]`` (validated by :class:`fltune.params.ControllerParams`).
    """

    __slots__ = ("_coef", "_z")

    def __init__(self, sos):
        self._coef = tuple((float(r[0]), float(r[1]), float(r[2]), float(r[4]), float(r[5])) for r in sos)
        self._z = [0.0] * (2 * len(self._coef))

    @property
    def n_sections(self) -> int:
        return len(self._coef)

    def reset(self) -> None:
        """Zero every state."""
        for i in range(len(self._z)):
            self._z[i] = 0.0

    def state(self) -> tuple[float, ...]:
        """States ``(z0_stage0, z1_stage0, z0_stage1, ...)``."""
        return tuple(self._z)

    def peek(self, x: float) -> tuple[float, list[float]]:
        """Output for input ``x`` and the new states, without committing them."""
        z = list(self._z)
        i = 0
        for b0, b1, b2, a1, a2 in self._coef:
            y = b0 * x + z[i]
            z[i] = b1 * x - a1 * y + z[i + 1]
            z[i + 1] = b2 * x - a2 * y
            x = y
            i += 2
        return x, z

    def commit(self, z: list[float]) -> None:
        """Adopt states returned by :meth:`peek`."""
        self._z = z

    def step(self, x: float) -> float:
        """Filter one sample (commit the state), return the output."""
        y, z = self.peek(x)
        self._z = z
        return y
