"""Exceptions shared by the library. The library raises; the CLI maps them to exit codes."""

from __future__ import annotations

__all__ = ["FltuneError", "InputError", "InfeasibleError"]


class FltuneError(Exception):
    """Base class of every error fltune raises on purpose."""


class InputError(FltuneError, ValueError):
    """Bad user input (robot file, model file, parameter file, log file, option).

    The message is one line: ``FILE: dotted.field.path: what was expected, got VALUE``.
    The CLI prints it and exits with code 2.

    Parameters
    ----------
    message : str
        What was expected and what was found.
    field : str, optional
        Dotted path of the offending field, e.g. ``link.section.thickness``.
    source : str, optional
        File name (or ``<dict>``) the field came from.
    """

    def __init__(self, message: str, field: str | None = None, source: str | None = None):
        self.field = field
        self.source = source
        self.detail = message
        parts = [p for p in (source, field) if p]
        super().__init__(": ".join(parts + [message]))


class InfeasibleError(FltuneError):
    """A design specification that cannot be met (e.g. no band-pass fits). Exit code 2.

    The message says what to change.
    """
