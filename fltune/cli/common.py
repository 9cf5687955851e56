"""Shared CLI helpers: error mapping to exit codes, output writing, shared options.

Exit codes: 0 success, 1 a check failed (verify), 2 bad input or infeasible specification.
Data goes to stdout, diagnostics and progress to stderr.
"""

from __future__ import annotations

import functools
import sys

import click

from fltune.errors import FltuneError, InfeasibleError, InputError

__all__ = ["handle_errors", "echo_err", "write_output", "ensure_output_dir"]


class FltuneClickError(click.ClickException):
    """A domain error shown as one line, exit code 2."""

    exit_code = 2

    def show(self, file=None):
        click.echo(f"fltune: error: {self.format_message()}", err=True)


def handle_errors(func):
    """Decorator for command callbacks: InputError/InfeasibleError -> one line on stderr, exit 2."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except FltuneError as exc:   # InputError, InfeasibleError, ...
            raise FltuneClickError(str(exc)) from None
        except OSError as exc:       # an unwritable/unreadable path the command did not name itself
            where = f"{exc.filename}: " if exc.filename else ""
            raise FltuneClickError(f"{where}cannot write or read the file ({exc.strerror or exc})") \
                from None
    return wrapper


def echo_err(message: str = "") -> None:
    """Print a diagnostic line on stderr."""
    click.echo(message, err=True)


def write_output(path, text: str, field: str = "--output") -> None:
    """Atomic write of a text output file (temp file + rename).

    An unwritable path is bad input: InputError naming ``field`` (the option), exit 2.
    """
    from fltune.fileio import atomic_write_text
    try:
        atomic_write_text(path, text)
    except OSError as exc:
        raise InputError(f"cannot write the file ({exc.strerror or exc})", field=field,
                         source=str(path)) from None


def ensure_output_dir(path, field: str) -> None:
    """Create ``path`` and prove it is writable before a long computation (InputError otherwise)."""
    import tempfile
    from pathlib import Path

    try:
        Path(path).mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise InputError(f"cannot write into this directory ({exc.strerror or exc})", field=field,
                         source=str(path)) from None
