"""Compile and load the exported C runtime: the flashed code, run inside fltune (``verify --runtime c``).

The shared library is built with the system C compiler from exactly the files ``fltune export --format
c`` writes (:func:`fltune.stages.export.c_header.render_c_files`: ``fltune_params.c`` with the literals of the
chosen precision and ``fltune_controller.c``), plus one small shim (:data:`SHIM_SOURCE`, never exported)
that converts the arguments to ``double`` and returns every signal of a step in one call. It is cached
by the SHA-256 of the sources, the precision, the compiler and its flags, in the fltune cache directory
(``$FLTUNE_CACHE_DIR``, else ``$XDG_CACHE_HOME/fltune``, else ``~/.cache/fltune``: the directory of
:func:`fltune.sim.fast.cache_dir`), and loaded through :mod:`ctypes`.

The build defines ``FLTUNE_ALLOW_UNVERIFIED``: verify judges a set before any verification record
exists (the firmware build keeps the ``#error`` of an unverified set).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from fltune.errors import InputError

__all__ = ["CompilerMissing", "find_c_compiler", "require_c_compiler", "build_runtime_library",
           "load_runtime_library", "N_SHIM_SIGNALS", "SHIM_SOURCE", "CFLAGS"]

#: compiler flags of the runtime library (strict C99, the firmware's -O2, no fast-math)
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror", "-pedantic",
          "-DFLTUNE_ALLOW_UNVERIFIED")

#: signals written by ``fltune_shim_step`` after the torque (order of the shim's ``out`` array)
SHIM_SIGNALS = ("proxy_angle", "proxy_velocity", "sliding_velocity", "coupling_error", "integral", "v_c",
                "theta_d_compensated", "torque_star", "torque_vb", "torque_gc", "torque_unclamped",
                "saturated", "actuator_saturated", "fault", "fault_now")
N_SHIM_SIGNALS = len(SHIM_SIGNALS)

SHIM_SOURCE = r"""/* fltune_shim.c -- verify's bridge to the exported runtime (not part of the export). */
#include <stddef.h>
#include "fltune_controller.h"

size_t fltune_shim_sizeof(void) { return sizeof(fltune_controller); }
void fltune_shim_init(fltune_controller *c) { fltune_init(c, &FLTUNE_PARAMS); }
unsigned fltune_shim_reset(fltune_controller *c, double theta)
{
    fltune_reset(c, (fltune_real)theta);
    return fltune_fault_flags(c);
}
int fltune_shim_set_payload(fltune_controller *c, double m) { return fltune_set_payload(c, (fltune_real)m); }
double fltune_shim_step(fltune_controller *c, double theta_d, double theta, double raw, double *out)
{
    const double tau = (double)fltune_step(c, (fltune_real)theta_d, (fltune_real)theta, (fltune_real)raw);
    out[0] = (double)fltune_proxy_angle(c);
    out[1] = (double)fltune_proxy_velocity(c);
    out[2] = (double)fltune_sliding_velocity(c);
    out[3] = (double)fltune_coupling_error(c);
    out[4] = (double)fltune_integral(c);
    out[5] = (double)fltune_v_c(c);
    out[6] = (double)fltune_theta_d_compensated(c);
    out[7] = (double)fltune_torque_star(c);
    out[8] = (double)fltune_torque_vb(c);
    out[9] = (double)fltune_torque_gc(c);
    out[10] = (double)fltune_torque_unclamped(c);
    out[11] = (double)fltune_saturated(c);
    out[12] = (double)fltune_actuator_saturated(c);
    out[13] = (double)fltune_fault_flags(c);
    out[14] = (double)fltune_fault_now(c);
    return tau;
}
"""


class CompilerMissing(InputError):
    """No C compiler to build the runtime with (``--runtime c``): exit 2."""


def find_c_compiler() -> str | None:
    """The system C compiler: ``$CC`` if set (must resolve to an executable), else ``cc``, ``gcc``,
    ``clang`` on ``PATH``; None when there is none."""
    cc = os.environ.get("CC")
    if cc is not None:
        return shutil.which(cc) if cc.strip() else None
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    return None


def require_c_compiler(field: str = "--runtime") -> str:
    """:func:`find_c_compiler` or :class:`CompilerMissing` (one line, exit 2)."""
    cc = find_c_compiler()
    if cc is None:
        raise CompilerMissing("c needs a C compiler to build the exported runtime, and none was found "
                              "($CC, cc, gcc, clang); install one or use --runtime python", field=field)
    return cc


def _cache_root() -> Path:
    """The fltune cache directory (one rule for every compiled artefact: fltune.sim.ccache)."""
    from fltune.sim.ccache import cache_dir
    return cache_dir()


def build_runtime_library(files: dict[str, str], precision: str = "double") -> Path:
    """Compile the export's C files into a shared library (cached by content hash).

    Parameters
    ----------
    files : dict
        Name -> text as returned by :func:`fltune.stages.export.c_header.render_c_files`.
    precision : {"double", "float"}
        ``fltune_real`` of the build (``-DFLTUNE_REAL_DOUBLE`` / ``-DFLTUNE_REAL_FLOAT``).

    Returns
    -------
    pathlib.Path
        The shared library.

    Raises
    ------
    CompilerMissing
        No C compiler.
    RuntimeError
        The compiler rejected the sources (a defect of fltune, not of the input).
    """
    if precision not in ("double", "float"):
        raise InputError(f"must be 'float' or 'double', got {precision!r}", field="--precision")
    cc = require_c_compiler()
    flags = (*CFLAGS, "-DFLTUNE_REAL_DOUBLE" if precision == "double" else "-DFLTUNE_REAL_FLOAT")
    h = hashlib.sha256()
    for part in (cc, *flags, SHIM_SOURCE, *(f"{k}\0{files[k]}" for k in sorted(files))):
        h.update(part.encode("utf-8", "surrogatepass") + b"\0")
    key = h.hexdigest()[:32]
    root = _cache_root() / "c_runtime"
    lib = root / f"fltune_runtime_{key}.so"
    if lib.is_file():
        return lib
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".build-", dir=root) as tmp:
        d = Path(tmp)
        for name, text in files.items():
            (d / name).write_text(text, encoding="utf-8")
        (d / "fltune_shim.c").write_text(SHIM_SOURCE, encoding="utf-8")
        out = d / lib.name
        cmd = [cc, *flags, f"-I{d}", str(d / "fltune_params.c"), str(d / "fltune_controller.c"),
               str(d / "fltune_shim.c"), "-lm", "-o", str(out)]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f"the C runtime did not compile ({' '.join(cmd)}):\n{res.stderr}")
        os.replace(out, lib)      # atomic: concurrent builders of the same key agree
    return lib


def load_runtime_library(path: Path) -> ctypes.CDLL:
    """Load a library of :func:`build_runtime_library` with the shim's signatures declared."""
    lib = ctypes.CDLL(str(path))
    vp, d, u = ctypes.c_void_p, ctypes.c_double, ctypes.c_uint
    lib.fltune_shim_sizeof.restype = ctypes.c_size_t
    lib.fltune_shim_sizeof.argtypes = []
    lib.fltune_shim_init.restype = None
    lib.fltune_shim_init.argtypes = [vp]
    lib.fltune_shim_reset.restype = u
    lib.fltune_shim_reset.argtypes = [vp, d]
    lib.fltune_shim_set_payload.restype = ctypes.c_int
    lib.fltune_shim_set_payload.argtypes = [vp, d]
    lib.fltune_shim_step.restype = d
    lib.fltune_shim_step.argtypes = [vp, d, d, d, ctypes.POINTER(d)]
    return lib
