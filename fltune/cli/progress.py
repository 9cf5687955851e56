"""Progress on stderr for long commands (docs/contracts.md, "CLI conventions").

Two things are reported:

- **steps** (``with progress.step("design"):``): one line when the step starts and one when it ends,
  with its wall time (``tune: design ...`` / ``tune: design done (11.7 s)``); ``detail(text)`` adds an
  indented line with ``-v`` (``fltune design`` describes each design step's result);
- **simulations** as a count (verify's progress protocol: ``progress(total=N)`` once, then
  ``progress(1, label)`` after each finished task).

On a TTY the count is click's progress bar (click is already a dependency; no other library is needed
for a count and an ETA). Elsewhere (a pipe, a CI log, click's CliRunner) it is plain lines at a bounded
rate: the first, then at most one every ``min_interval_s`` seconds, then the last, so a log shows the
run advancing without one line per simulation. ``-q`` silences both, ``-v`` adds each finished task's
label to the plain lines.
"""

from __future__ import annotations

import contextlib
import sys
import time
from typing import Callable, TextIO

import click

__all__ = ["StepProgress", "PLAIN_INTERVAL_S"]

#: at most one plain progress line per this many seconds when stderr is not a TTY (start and end always)
PLAIN_INTERVAL_S = 2.0


class StepProgress:
    """Steps with their times and a simulation count, on stderr.

    Parameters
    ----------
    prefix : str
        Command name at the start of each line (``"tune"``).
    enabled : bool
        False for ``-q`` or ``--json`` runs that want nothing on stderr.
    tty : bool, optional
        Draw a bar (default: whether ``stream`` is a terminal).
    stream : file, optional
        Default ``sys.stderr`` (looked up at each call, so click's test runner captures it).
    min_interval_s : float
        Least time between two plain lines of the count.
    clock : callable
        Seconds, monotonic (injectable for tests).
    verbose : bool
        Plain lines name the last finished task.
    """

    def __init__(self, prefix: str, *, enabled: bool = True, tty: bool | None = None,
                 stream: TextIO | None = None, min_interval_s: float = PLAIN_INTERVAL_S,
                 clock: Callable[[], float] = time.monotonic, verbose: bool = False):
        self.prefix = prefix
        self.enabled = bool(enabled)
        self._stream = stream
        self.tty = bool(tty) if tty is not None else _isatty(self.stream)
        self.min_interval_s = float(min_interval_s)
        self.clock = clock
        self.verbose = bool(verbose)
        self.timings: dict[str, float] = {}
        self.total = 0
        self.done = 0
        self._what = "simulations"
        self._bar = None
        self._last_line = -float("inf")
        self._t_count = 0.0

    @property
    def stream(self) -> TextIO:
        return self._stream if self._stream is not None else sys.stderr

    # ----------------------------------------------------------------------------- plain output
    def line(self, text: str) -> None:
        """One line on the stream (nothing when disabled)."""
        if self.enabled:
            self.close_bar()
            click.echo(f"{self.prefix}: {text}", file=self.stream)

    def detail(self, text: str) -> None:
        """A detail line (indented), only with ``-v``."""
        if self.verbose:
            self.line(f"  {text}")

    # ------------------------------------------------------------------------------------ steps
    @contextlib.contextmanager
    def step(self, name: str, detail: str = ""):
        """Report ``name`` as it starts and as it ends, with its wall time (kept in ``timings``)."""
        t0 = self.clock()
        self.line(f"{name} ...{f' ({detail})' if detail else ''}")
        try:
            yield self
        finally:
            self.close_bar()
        dt = self.clock() - t0
        self.timings[name] = dt
        self.line(f"{name} done ({dt:.1f} s)")

    # ---------------------------------------------------------------- verify's progress protocol
    def __call__(self, n: int = 0, label: str = "", total: int | None = None) -> None:
        if total is not None:
            self.start_count(int(total))
            return
        self.done += int(n)
        if not self.enabled or not self.total:
            return
        if self._bar is not None:
            self._bar.update(int(n))
            if self.done >= self.total:
                self.close_bar()
            return
        now = self.clock()
        if self.done >= self.total or now - self._last_line >= self.min_interval_s:
            self._last_line = now
            tail = f", last {label}" if (self.verbose and label) else ""
            click.echo(f"{self.prefix}: {self.done}/{self.total} {self._what} done "
                       f"({now - self._t_count:.0f} s{tail})", file=self.stream)

    def start_count(self, total: int, what: str = "simulations") -> None:
        """Begin a count of ``total`` items (verify calls this through ``progress(total=...)``)."""
        self.close_bar()
        self.total, self.done, self._what = int(total), 0, what
        self._t_count = self.clock()
        if not self.enabled or not self.total:
            return
        if self.tty:
            self._bar = click.progressbar(length=self.total, label=f"{self.prefix}: {what}",
                                          file=self.stream, show_pos=True, show_eta=True)
            self._bar.__enter__()
        else:
            self._last_line = self._t_count
            click.echo(f"{self.prefix}: 0/{self.total} {what} started", file=self.stream)

    def close_bar(self) -> None:
        """Finish a drawn bar (a newline after it)."""
        if self._bar is not None:
            bar, self._bar = self._bar, None
            bar.__exit__(None, None, None)


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False
