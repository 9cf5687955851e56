"""Export a design parameter set for any runtime: flat YAML/JSON, ROS 2 parameters, C header + C
reference runtime, and closed-loop test vectors.

Everything is rendered from one canonical flat dict (:func:`runtime_data`); no timestamps, so the same
PARAMS.yaml gives byte-identical files. See docs/firmware-integration.md.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

from fltune.export.runtime_file import (CONTROLLER_VARIANTS, RUNTIME_SCHEMA_VERSION, render_json,
                                        render_yaml, runtime_data)

__all__ = ["FORMATS", "FILE_NAMES", "CONTROLLER_VARIANTS", "RUNTIME_SCHEMA_VERSION", "runtime_data",
           "render_exports", "write_exports", "render_yaml", "render_json"]

FORMATS = ("yaml", "json", "ros2", "c")
#: file (or directory, for "c") each format gets inside ``write_exports``' out_dir
FILE_NAMES = {"yaml": "fltune_params.yaml", "json": "fltune_params.json",
              "ros2": "fltune_params_ros2.yaml", "c": "c"}


def render_exports(params: dict[str, Any], formats: Iterable[str] = FORMATS, precision: str = "float",
                   *, controller: str = "fl-vb-psmc", node: str = "fltune_controller",
                   source: str = "<params>") -> dict[str, str]:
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
    """
    from fltune.errors import InputError
    formats = tuple(formats)
    for f in formats:
        if f not in FORMATS:
            raise InputError(f"must be one of {', '.join(FORMATS)}, got {f!r}", field="--format")
    data = runtime_data(params, controller=controller, source=source)
    out: dict[str, str] = {}
    for f in formats:
        if f == "yaml":
            out[FILE_NAMES["yaml"]] = render_yaml(data)
        elif f == "json":
            out[FILE_NAMES["json"]] = render_json(data)
        elif f == "ros2":
            from fltune.export.ros2 import render_ros2
            out[FILE_NAMES["ros2"]] = render_ros2(data, node=node)
        else:
            from fltune.export.c_header import render_c_files
            for name, text in render_c_files(data, precision=precision).items():
                out[f"{FILE_NAMES['c']}/{name}"] = text
    return out


def write_exports(params: dict[str, Any], out_dir, formats: Iterable[str] = FORMATS,
                  precision: str = "float", *, controller: str = "fl-vb-psmc",
                  node: str = "fltune_controller", source: str = "<params>") -> list[Path]:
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
    texts = render_exports(params, formats, precision, controller=controller, node=node, source=source)
    out = Path(out_dir)
    written = []
    for rel, text in texts.items():
        path = out / rel
        atomic_write_text(path, text)
        written.append(path)
    return written
