"""Outputs stay whole (issue 14): overwriting keeps the mode, a set of files is written as a set (a
full disk while staging changes nothing), error lines are one bounded line, and interrupts and
last-resort errors map to their exit codes without a traceback."""

from __future__ import annotations

import errno
import os
import stat

import click
import pytest
from click.testing import CliRunner

from fltune.fileio import atomic_write_files, atomic_write_text


def test_overwrite_keeps_the_mode(tmp_path):
    p = tmp_path / "f.txt"
    p.write_text("old")
    os.chmod(p, 0o640)
    atomic_write_text(p, "new")
    assert p.read_text() == "new" and stat.S_IMODE(os.stat(p).st_mode) == 0o640


def test_full_disk_while_staging_a_set_leaves_the_old_set(tmp_path, monkeypatch):
    h, c = tmp_path / "fltune_params.h", tmp_path / "fltune_params.c"
    h.write_text("old header")
    c.write_text("old source")
    real_fdopen = os.fdopen
    calls = {"n": 0}

    class Full:
        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *a):
            self.fh.close()

        def write(self, data):
            raise OSError(errno.ENOSPC, "No space left on device")

    def fdopen(fd, *a, **k):
        calls["n"] += 1
        fh = real_fdopen(fd, *a, **k)
        return fh if calls["n"] == 1 else Full(fh)     # the second file hits a full disk

    monkeypatch.setattr(os, "fdopen", fdopen)
    with pytest.raises(OSError) as exc:
        atomic_write_files({h: "new header", c: "new source"})
    assert exc.value.errno == errno.ENOSPC and str(c) in str(exc.value)
    assert (h.read_text(), c.read_text()) == ("old header", "old source")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fltune_params.c", "fltune_params.h"]


def test_a_set_is_written_whole(tmp_path):
    files = {tmp_path / "a": "1", tmp_path / "sub" / "b": b"2"}
    atomic_write_files(files)
    assert (tmp_path / "a").read_text() == "1" and (tmp_path / "sub" / "b").read_bytes() == b"2"


def _command(exc):
    from fltune.cli.common import handle_errors

    @click.command()
    @handle_errors
    def cmd():
        import warnings
        warnings.warn("overflow encountered", RuntimeWarning)
        raise exc
    return cmd


@pytest.mark.parametrize("exc, code, start", [
    (KeyboardInterrupt(), 130, "fltune: interrupted"),
    (RecursionError(), 2, "fltune: error:"), (MemoryError(), 2, "fltune: error:"),
    (OverflowError("x"), 2, "fltune: error:"),
    (UnicodeEncodeError("utf-8", "\ud800", 0, 1, "surrogates not allowed"), 2, "fltune: error:"),
    (__import__("numpy").linalg.LinAlgError("SVD did not converge"), 2, "fltune: error:"),
])
def test_last_resort_errors_are_one_line(exc, code, start):
    res = CliRunner().invoke(_command(exc), [])
    assert res.exit_code == code
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(start), res.stderr   # the warning was dropped
    assert "Traceback" not in res.stderr


def test_error_lines_are_one_bounded_printable_line():
    from fltune.cli.common import MAX_ERROR_CHARS
    from fltune.errors import InputError
    res = CliRunner().invoke(_command(InputError("x\n" * 5000 + "\udcff", field="f", source="s")), [])
    lines = res.stderr.splitlines()
    assert res.exit_code == 2 and len(lines) == 1 and len(lines[0]) <= MAX_ERROR_CHARS + 20


def test_other_exceptions_are_not_swallowed():
    res = CliRunner().invoke(_command(KeyError("bug")), [])
    assert isinstance(res.exception, KeyError)    # a programming error stays visible
