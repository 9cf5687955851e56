"""Export a design parameter set for any runtime: flat YAML/JSON, ROS 2 parameters, C header + C
reference runtime, and closed-loop test vectors.

Everything is rendered from one canonical flat dict (:func:`runtime_data`); no timestamps, so the same
PARAMS.yaml gives byte-identical files. Every format also carries a ``verification`` block
(:func:`fltune.stages.verify.record.verification_block`: ``passed`` false unless a verification record that
judged these exact bytes passed). See docs/firmware-integration.md.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

from fltune.stages.export.runtime_file import (CONTROLLER_VARIANTS, RUNTIME_SCHEMA_VERSION, render_json,
                                        render_yaml, runtime_data)

__all__ = ["FORMATS", "FILE_NAMES", "CONTROLLER_VARIANTS", "RUNTIME_SCHEMA_VERSION", "runtime_data",
           "render_exports", "write_exports", "write_export_set", "render_yaml", "render_json"]

FORMATS = ("yaml", "json", "ros2", "c")
#: file (or directory, for "c") each format gets inside ``write_exports``' out_dir
FILE_NAMES = {"yaml": "fltune_params.yaml", "json": "fltune_params.json",
              "ros2": "fltune_params_ros2.yaml", "c": "c"}


def render_exports(params: dict[str, Any], formats: Iterable[str] = FORMATS, precision: str = "float",
                   *, controller: str = "fl-vb-psmc", node: str = "fltune_controller",
                   source: str = "<params>", verification: dict[str, Any] | None = None) -> dict[str, str]:
    """Render the requested formats in memory: relative path -> text (C files under ``c/``).

    Parameters
    ----------
    params : dict
        Design parameter set (schema ``fltune-params/1``).
    formats : iterable of {"yaml", "json", "ros2", "c"}
    precision : {"float", "double"}
        Default ``fltune_real`` of the C header.
    controller : str
        Controller variant (one of :data:`CONTROLLER_VARIANTS`), default the designed fl-vb-psmc.
    node : str
        ROS 2 node name.
    source : str
        File name for error messages.
    verification : dict, optional
        The ``verification`` block (:func:`fltune.stages.verify.record.verification_block`); default: not
        verified (``passed`` false, no hashes).
    """
    from fltune.errors import InputError
    from fltune.stages.verify.record import verification_block
    formats = tuple(formats)
    for f in formats:
        if f not in FORMATS:
            raise InputError(f"must be one of {', '.join(FORMATS)}, got {f!r}", field="--format")
    data = runtime_data(params, controller=controller, source=source)
    # the block sits beside the flat parameters, outside params_hash: same parameters, same hash
    data["verification"] = dict(verification) if verification is not None else verification_block(None)
    out: dict[str, str] = {}
    for f in formats:
        if f == "yaml":
            out[FILE_NAMES["yaml"]] = render_yaml(data)
        elif f == "json":
            out[FILE_NAMES["json"]] = render_json(data)
        elif f == "ros2":
            from fltune.stages.export.ros2 import render_ros2
            out[FILE_NAMES["ros2"]] = render_ros2(data, node=node)
        else:
            from fltune.stages.export.c_header import render_c_files
            for name, text in render_c_files(data, precision=precision).items():
                out[f"{FILE_NAMES['c']}/{name}"] = text
    return out


def write_exports(params: dict[str, Any], out_dir, formats: Iterable[str] = FORMATS,
                  precision: str = "float", *, controller: str = "fl-vb-psmc",
                  node: str = "fltune_controller", source: str = "<params>",
                  verification: dict[str, Any] | None = None) -> list[Path]:
    """Write the exports into ``out_dir`` (contract used by ``fltune tune``).

    Files: ``fltune_params.yaml``, ``fltune_params.json``, ``fltune_params_ros2.yaml`` and the directory
    ``c/`` (``fltune_params.h``, ``fltune_params.c``, ``fltune_controller.h``, ``fltune_controller.c``).
    Everything is rendered before the first byte is written; each file is written atomically.

    Returns
    -------
    list of pathlib.Path
        The written files, in a deterministic order.
    """
    from fltune.fileio import atomic_write_text
    texts = render_exports(params, formats, precision, controller=controller, node=node, source=source,
                           verification=verification)
    out = Path(out_dir)
    written = []
    for rel, text in texts.items():
        path = out / rel
        atomic_write_text(path, text)
        written.append(path)
    return written


def write_export_set(params: dict[str, Any], out_dir, formats: Iterable[str] = FORMATS,
                     precision: str = "float", *, controller: str = "fl-vb-psmc",
                     node: str = "fltune_controller", source: str = "<params>",
                     verification: dict[str, Any] | None = None) -> list[Path]:
    """Write a whole export set as one unit: staged in a sibling directory, then renamed to ``out_dir``.

    ``out_dir`` is replaced entirely (``fltune tune``'s ``export/``: a directory fltune owns), so a
    reader never sees a half-written set or a mix of an old and a new set. Arguments as
    :func:`write_exports`.

    Returns
    -------
    list of pathlib.Path
        The files of the set under ``out_dir``, in a deterministic order.
    """
    import shutil
    import tempfile

    out = Path(out_dir)
    texts = render_exports(params, formats, precision, controller=controller, node=node, source=source,
                           verification=verification)  # bad input fails before anything is written
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.staging-", dir=out.parent))
    old = None
    try:
        for rel, text in texts.items():
            (stage / rel).parent.mkdir(parents=True, exist_ok=True)
            (stage / rel).write_bytes(text.encode("utf-8"))
        stage.chmod(0o777 & ~_umask())
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
            out.rename(old / out.name)
        stage.rename(out)
        stage = None
    finally:
        if stage is not None:
            shutil.rmtree(stage, ignore_errors=True)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    return [out / rel for rel in texts]


def remove_export_set(out_dir) -> list[Path]:
    """Remove the files of an export set from ``out_dir`` (a stale set must not stay beside a failed
    verification). Only the set's own file names are removed, then the directories if left empty.

    Returns
    -------
    list of pathlib.Path
        The files removed.
    """
    from fltune.stages.export.c_header import RUNTIME_FILES
    out = Path(out_dir)
    names = [FILE_NAMES[f] for f in ("yaml", "json", "ros2")] + \
        [f"{FILE_NAMES['c']}/{n}" for n in ("fltune_params.h", "fltune_params.c", *RUNTIME_FILES)]
    removed = []
    for rel in names:
        p = out / rel
        if p.is_file():
            p.unlink()
            removed.append(p)
    for d in (out / FILE_NAMES["c"], out):
        try:
            d.rmdir()
        except OSError:
            pass
    return removed


def _umask() -> int:
    import os
    mask = os.umask(0)
    os.umask(mask)
    return mask
