"""Shared objects compiled from generated C, cached by content hash (fast and compiled loops).

The compiler is ``$CC`` (default ``gcc``); flags :data:`COMPILE_FLAGS` (``-ffp-contract=off``: no fused
multiply-adds, so the compiled code rounds like the CasADi virtual machine and the Python reference).
The cache directory is ``$FLTUNE_CACHE_DIR``, else ``$XDG_CACHE_HOME/fltune``, else
``~/.cache/fltune``. ``FLTUNE_SIM_COMPILE=0`` disables compilation (the callers fall back).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

__all__ = ["cache_dir", "compiler", "compile_flags", "build_shared", "COMPILE_FLAGS"]

#: Flags of every simulator shared object.
COMPILE_FLAGS = ("-O1", "-fPIC", "-shared", "-ffp-contract=off")


def cache_dir() -> Path:
    """Directory of the compiled shared objects."""
    d = os.environ.get("FLTUNE_CACHE_DIR")
    if d:
        return Path(d)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "fltune"


def compiler() -> str | None:
    """The C compiler's command, or None (none on PATH, or ``FLTUNE_SIM_COMPILE=0``)."""
    if os.environ.get("FLTUNE_SIM_COMPILE", "1") == "0":
        return None
    cc = os.environ.get("CC", "gcc")
    return cc if shutil.which(cc) is not None else None


def compile_flags() -> list[str]:
    return list(COMPILE_FLAGS)


def build_shared(name: str, key_text: str, write_source) -> Path | None:
    """Path of the cached ``name_<hash>.so`` for ``key_text``, compiling it when absent.

    ``write_source(tmpdir) -> Path`` writes the C file to compile. Returns None without a compiler or
    when compilation fails. The object is staged in a temporary directory and renamed into place, so
    concurrent processes never load half a file.
    """
    cc = compiler()
    if cc is None:
        return None
    flags = compile_flags()
    key = hashlib.sha256((key_text + " ".join([cc] + flags)).encode())
    d = cache_dir()
    so = d / f"{name}_{key.hexdigest()[:24]}.so"
    if so.exists():
        return so
    try:
        d.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=d) as tmp:
            src = write_source(tmp)
            out = Path(tmp) / f"{name}.so"
            subprocess.run([cc, *flags, str(src), "-o", str(out), "-lm"],
                           check=True, capture_output=True, timeout=600)
            os.replace(out, so)
    except (OSError, subprocess.SubprocessError):
        return None
    return so
