"""Shared CLI helpers: error mapping to exit codes, output writing, shared options.

Exit codes: 0 success, 1 a check failed (verify), 2 bad input or infeasible specification, 130
interrupted (SIGINT or SIGTERM).
Data goes to stdout, diagnostics and progress to stderr.
"""

from __future__ import annotations

import functools
import sys

import click

from fltune.errors import FltuneError, InfeasibleError, InputError

__all__ = ["handle_errors", "echo_err", "write_output", "ensure_output_dir", "one_line",
           "EXIT_INTERRUPTED", "MAX_ERROR_CHARS", "MONTE_CARLO_DEFAULT", "verbosity_options",
           "verbosity", "yes_no", "echo_detail"]

#: Monte Carlo samples of verify's robustness scenario, the default of BOTH ``fltune verify`` and
#: ``fltune tune`` (one constant, so the step-by-step path and tune judge the same evidence). Cost: one
#: short free-motion run each (~0.3-0.6 s on one core at the paper recipe's 1 kHz), on top of the
#: payload corners; docs/contracts.md, "CLI conventions".
MONTE_CARLO_DEFAULT = 16


#: longest error line printed, characters (an error line is never longer than a screen)
MAX_ERROR_CHARS = 600
#: exit code of an interrupted command (SIGINT or SIGTERM), the shell convention 128 + SIGINT
EXIT_INTERRUPTED = 130


def one_line(message: str, limit: int = MAX_ERROR_CHARS) -> str:
    """One printable line: newlines folded, lone surrogates escaped, at most ``limit`` characters."""
    text = " ".join(str(message).split())
    text = text.encode("utf-8", "backslashreplace").decode("utf-8")
    return text if len(text) <= limit else text[: limit - 3] + "..."


class FltuneClickError(click.ClickException):
    """A domain error shown as one line, exit code 2."""

    exit_code = 2

    def show(self, file=None):
        click.echo(f"fltune: error: {one_line(self.format_message())}", err=True)


#: exception class names treated as a numerical failure of an absurd input (exit 2, one line)
_NUMERICAL_FAILURES = frozenset({"LinAlgError", "ArpackError", "ArpackNoConvergence",
                                 "FloatingPointError", "ZeroDivisionError"})


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread like KeyboardInterrupt for SIGINT."""


def _raise_terminated(signum, frame):
    raise _Terminated()


def _install_sigterm():
    import signal
    import threading
    if threading.current_thread() is not threading.main_thread():
        return None
    try:
        return signal.signal(signal.SIGTERM, _raise_terminated)
    except (ValueError, OSError):   # pragma: no cover - not the main interpreter
        return None


def _restore_sigterm(previous) -> None:
    import signal
    if previous is not None:
        try:
            signal.signal(signal.SIGTERM, previous)
        except (ValueError, OSError):  # pragma: no cover
            pass


def _interrupted(which: str):
    click.echo(f"fltune: interrupted ({which}); outputs are written whole or not at all",
               err=True)
    return click.exceptions.Exit(EXIT_INTERRUPTED)


def handle_errors(func):
    """Decorator for command callbacks: every failure is one line on stderr and an exit code.

    - InputError/InfeasibleError (any FltuneError), OSError: exit 2;
    - SIGINT (KeyboardInterrupt) and SIGTERM: exit 130 with one line;
    - the last-resort guards RecursionError, MemoryError, OverflowError and UnicodeError: exit 2
      with one line (their causes are refused by the input validation; these keep a missed case
      from ever becoming a traceback);
    - numpy/Python warnings raised by a command that then fails are dropped (the error line comes
      alone); on success they are shown after the command.
    """
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        import warnings
        previous = _install_sigterm()
        caught: list = []
        ok = False
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("default")
                result = func(*args, **kwargs)
            ok = True
            return result
        except FltuneError as exc:   # InputError, InfeasibleError, ...
            raise FltuneClickError(str(exc)) from None
        except OSError as exc:       # an unwritable/unreadable path the command did not name itself
            where = f"{exc.filename}: " if exc.filename else ""
            raise FltuneClickError(f"{where}cannot write or read the file ({exc.strerror or exc})") \
                from None
        except KeyboardInterrupt:
            raise _interrupted("SIGINT") from None
        except _Terminated:
            raise _interrupted("SIGTERM") from None
        except RecursionError:
            raise FltuneClickError("an input nests too deeply to be processed (limit the nesting "
                                   "of the files given)") from None
        except MemoryError:
            raise FltuneClickError("ran out of memory: an input asks for more than this machine "
                                   "has (check sizes, rates and limits in the files given)") from None
        except OverflowError as exc:
            raise FltuneClickError(f"a number overflowed ({exc}): an input value is out of any "
                                   "physical range") from None
        except UnicodeError as exc:
            raise FltuneClickError(f"text that cannot be encoded or decoded ({exc.__class__.__name__}: "
                                   f"{exc.reason}); use printable UTF-8 text") from None
        except Exception as exc:     # numerical failures that input validation missed
            if type(exc).__name__ not in _NUMERICAL_FAILURES:
                raise
            raise FltuneClickError(f"a numerical routine failed ({type(exc).__name__}: "
                                   f"{str(exc)[:200]}): an input is outside the range the model "
                                   "can be computed for; check the magnitudes in the files given") \
                from None
        finally:
            _restore_sigterm(previous)
            if ok:
                for w in caught:
                    warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    return wrapper


def verbosity() -> int:
    """The command's verbosity: -1 with ``-q``, 0 by default, 1 with ``-v`` (2 with ``-vv``)."""
    ctx = click.get_current_context(silent=True)
    return int(ctx.meta.get("fltune.verbosity", 0)) if ctx is not None else 0


def _set_verbosity(ctx, param, value):
    if param.name == "quiet" and value:
        ctx.meta["fltune.verbosity"] = -1
    elif param.name == "verbose" and value and ctx.meta.get("fltune.verbosity", 0) >= 0:
        ctx.meta["fltune.verbosity"] = int(value)
    return value


def verbosity_options(func):
    """``-q/--quiet`` (no progress, no diagnostics on stderr; errors still print) and ``-v/--verbose``
    (more detail; repeatable). Not passed to the callback: read them with :func:`verbosity`."""
    func = click.option("-v", "--verbose", count=True, expose_value=False, is_eager=True,
                        callback=_set_verbosity,
                        help="More detail on stderr (repeatable).")(func)
    func = click.option("-q", "--quiet", is_flag=True, expose_value=False, is_eager=True,
                        callback=_set_verbosity,
                        help="No progress and no diagnostics on stderr (errors still print).")(func)
    return func


def echo_err(message: str = "") -> None:
    """Print a diagnostic line on stderr (silenced by ``-q``)."""
    if verbosity() >= 0:
        click.echo(message, err=True)


def echo_detail(message: str = "") -> None:
    """Print a detail line on stderr, only with ``-v``."""
    if verbosity() >= 1:
        click.echo(message, err=True)


def yes_no(value) -> str:
    """A boolean as the CLI prints it: ``yes``/``no`` (``n/a`` for None), never True/False."""
    return "n/a" if value is None else ("yes" if value else "no")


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
