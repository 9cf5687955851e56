"""MATLAB ``.mat`` logs: v4/v5/v7 through :func:`scipy.io.loadmat`, v7.3 (HDF5) through h5py.

What is accepted (each numeric vector becomes a named column)
-------------------------------------------------------------
- **variables as vectors**: ``time``, ``strain``, ... as 1xN or Nx1 numeric arrays;
- **a matrix with named columns**: ``X`` (N x m, samples along the longer axis) is offered as
  ``X(:,1)`` ... ``X(:,m)``; with a cell array (or char matrix) of m names in ``X_names``, or in
  ``names``/``columns``/``header``/``labels`` when ``X`` is the only matrix, the columns also
  answer to those names (units allowed: ``'angle [deg]'``);
- **a struct** ``S`` with vector fields: ``S.time``, ``S.strain`` (also by the bare field name when
  that is unique in the file); nested structs as ``S.a.b``;
- **Simulink "Structure With Time"** (To Workspace / logging): ``S.time`` plus ``S.signals``, a
  struct (array) with ``values`` (N x d), ``label`` and ``blockName``: signal k is offered as
  ``S.signals(k).values`` (``S.signals.values`` for one signal), by its ``label`` (``'strain'``),
  and for d > 1 as ``...(:,j)`` / ``label(j)``.

MATLAB ``table``/``timeseries`` objects and ``Simulink.SimulationData.Dataset`` are class objects
that scipy cannot read: they are refused with the conversion to use. Names match
case-insensitively; a name that matches more than one column is refused (name it fully).
"""

from __future__ import annotations

import warnings as _warnings

import numpy as np

from fltune.errors import InputError
from fltune.ident.columns import Column, _norm_name, split_unit

__all__ = ["read_mat_columns", "mat_version", "MAX_MAT_ELEMENTS"]

#: most numeric elements read from one .mat file (32e6 doubles: 256 MB)
MAX_MAT_ELEMENTS = 32_000_000
_NAMES_VARS = ("names", "columns", "header", "labels")
_OBJECT_FIX = ("a MATLAB class object (table, timeseries, Simulink Dataset) that scipy cannot read;"
               " save plain arrays or a struct instead, e.g. S = table2struct(T,'ToScalar',true) or "
               "log the signal 'Structure With Time', then save('log.mat','-struct','S')")


def mat_version(path, src: str) -> str:
    """``"4"``, ``"5"`` (v5/v6/v7) or ``"7.3"`` (HDF5), from the file header."""
    with open(path, "rb") as fh:
        head = fh.read(128)
        fh.seek(512)
        hdf = fh.read(8)
    if hdf == b"\x89HDF\r\n\x1a\n" or b"MATLAB 7.3" in head[:116]:
        return "7.3"
    if head[:6] == b"MATLAB":
        return "5"
    if len(head) < 20:
        raise InputError("is not a MATLAB .mat file (shorter than a .mat header); expected a .mat "
                         "saved by MATLAB/Simulink or scipy.io.savemat", source=src)
    return "4"           # no text header: a v4 file, or not a .mat at all (loadmat decides)


def _load_v5(path, src):
    from scipy.io import loadmat, whosmat
    try:
        with _warnings.catch_warnings(record=True) as caught:
            _warnings.simplefilter("always")
            info = whosmat(path)
            total = sum(int(np.prod(shape)) for _, shape, _ in info)
            if total > MAX_MAT_ELEMENTS:
                raise InputError(f"holds {total} elements, more than the limit of a log "
                                 f"({MAX_MAT_ELEMENTS}): save only the log's signals", source=src)
            data = loadmat(path, simplify_cells=True)
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 - scipy raises many kinds on a corrupt file
        raise InputError(f"cannot read as a MATLAB .mat file ({exc.__class__.__name__}: "
                         f"{str(exc)[:120]})", source=src) from None
    if any("unreadable" in str(w.message).lower() or "opaque" in str(w.message).lower()
           for w in caught):
        data["__objects__"] = True
    classes = {name: cls for name, _, cls in info}
    return {k: v for k, v in data.items() if not k.startswith("__")}, classes


def _load_v73(path, src):
    try:
        import h5py
    except ImportError:
        raise InputError("is a MATLAB v7.3 (HDF5) file, and reading it needs the h5py package, "
                         "which is not installed: pip install h5py, or save the log as -v7 "
                         "(save('log.mat', ..., '-v7'))", source=src) from None
    budget = [MAX_MAT_ELEMENTS]

    def conv(f, node):
        cls = node.attrs.get("MATLAB_class", b"")
        cls = cls.decode() if isinstance(cls, bytes) else str(cls)
        if isinstance(node, h5py.Group):
            if cls and cls != "struct":
                return _Opaque(cls)
            d = {k: conv(f, node[k]) for k in node.keys() if not k.startswith("#")}
            lens = {len(v) if isinstance(v, list) else -1 for v in d.values()}
            if len(lens) == 1 and min(lens) > 1:      # a struct array: fields of references
                n = lens.pop()
                return [{k: v[i] for k, v in d.items()} for i in range(n)]
            return d
        if node.attrs.get("MATLAB_empty", 0):
            return np.zeros(0)
        budget[0] -= int(node.size)
        if budget[0] < 0:
            raise InputError(f"holds more than the limit of a log ({MAX_MAT_ELEMENTS} elements): "
                             "save only the log's signals", source=src)
        if node.dtype == h5py.ref_dtype:
            items = [conv(f, f[r]) for r in np.asarray(node[()]).T.ravel()]
            return items[0] if len(items) == 1 else items
        arr = np.asarray(node[()]).T          # MATLAB is column-major
        if cls == "char":
            return "".join(chr(c) for c in arr.ravel())
        if cls and cls not in ("double", "single", "logical") and not cls.startswith(("int", "uint")):
            return _Opaque(cls)
        return np.squeeze(arr) if arr.ndim == 2 and 1 in arr.shape else arr

    try:
        with h5py.File(path, "r") as f:
            return {k: conv(f, f[k]) for k in f.keys() if not k.startswith("#")}, {}
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001
        raise InputError(f"cannot read as a MATLAB v7.3 (HDF5) file ({exc.__class__.__name__}: "
                         f"{str(exc)[:120]})", source=src) from None


class _Opaque:
    def __init__(self, cls):
        self.cls = cls


def _numeric(v) -> np.ndarray | None:
    if isinstance(v, (bool, int, float)) and not isinstance(v, complex):
        return None                     # a scalar is no column
    if isinstance(v, np.ndarray) and v.dtype.kind in "biuf" and v.ndim in (1, 2) and v.size >= 2:
        return v
    return None


def _names_list(v) -> list[str] | None:
    if isinstance(v, str):
        return None
    if isinstance(v, (list, tuple)) and all(isinstance(s, str) for s in v):
        return [str(s) for s in v]
    if isinstance(v, np.ndarray) and v.dtype.kind in "US" and v.ndim == 1:
        return [str(s) for s in v]
    if isinstance(v, np.ndarray) and v.dtype == object and all(isinstance(s, str) for s in v.ravel()):
        return [str(s) for s in v.ravel()]
    return None


class _Builder:
    def __init__(self, src):
        self.src = src
        self.cols: list[tuple[str, list[str], np.ndarray]] = []
        self.objects: list[str] = []

    def add(self, label, aliases, arr):
        self.cols.append((label, aliases, np.asarray(arr, dtype=float).ravel()))

    def matrix(self, label, arr, names=None):
        a = arr if arr.shape[0] >= arr.shape[1] else arr.T
        m = a.shape[1]
        for j in range(m):
            aliases = []
            if names is not None and len(names) == m:
                aliases.append(names[j])
            self.add(f"{label}(:,{j + 1})", aliases, a[:, j])

    def value(self, label, v, aliases=(), depth=0):
        if isinstance(v, _Opaque) or type(v).__name__ == "MatlabOpaque":
            self.objects.append(label)
            return
        a = _numeric(v)
        if a is not None:
            if a.ndim == 1 or 1 in a.shape:
                self.add(label, list(aliases), a)
            else:
                self.matrix(label, a)
            return
        if isinstance(v, dict) and depth < 4:
            if "time" in v and "signals" in v:
                self.simulink(label, v)
                return
            for k, sub in v.items():
                self.value(f"{label}.{k}", sub, aliases=(k,), depth=depth + 1)

    def simulink(self, label, v):
        t = _numeric(v.get("time"))
        if t is not None:
            self.add(f"{label}.time", ["time"], t)
        sig = v.get("signals")
        sigs = sig if isinstance(sig, list) else [sig]
        for k, s in enumerate(sigs, start=1):
            if not isinstance(s, dict):
                continue
            base = f"{label}.signals({k})" if len(sigs) > 1 else f"{label}.signals"
            short = f"signals({k})" if len(sigs) > 1 else "signals"
            vals = _numeric(s.get("values"))
            lab = s.get("label") if isinstance(s.get("label"), str) else ""
            if vals is None:
                continue
            if vals.ndim == 1 or 1 in vals.shape:
                self.add(f"{base}.values", [f"{short}.values"] + ([lab] if lab else []), vals)
            else:
                a = vals if vals.shape[0] >= vals.shape[1] else vals.T
                for j in range(a.shape[1]):
                    al = [f"{short}.values(:,{j + 1})"]
                    if lab:
                        n, u = split_unit(lab)
                        al.append(f"{n}({j + 1})" + (f" [{u}]" if u else ""))
                    self.add(f"{base}.values(:,{j + 1})", al, a[:, j])


def read_mat_columns(path, src: str) -> list[tuple[Column, np.ndarray]]:
    """The columns a .mat log offers (module docstring), each with its float vector.

    Raises
    ------
    InputError
        Not a .mat file, unreadable, v7.3 without h5py, larger than :data:`MAX_MAT_ELEMENTS`.
    """
    ver = mat_version(path, src)
    data, _classes = _load_v73(path, src) if ver == "7.3" else _load_v5(path, src)
    b = _Builder(src)
    matrices = [k for k, v in data.items() if (a := _numeric(v)) is not None and a.ndim == 2
                and 1 not in a.shape]
    for k, v in data.items():
        if k == "__objects__":
            b.objects.append("(unreadable variable)")
            continue
        a = _numeric(v)
        if a is not None and a.ndim == 2 and 1 not in a.shape:
            names = _names_list(data.get(f"{k}_names"))
            if names is None and len(matrices) == 1:
                names = next((_names_list(data[n]) for n in _NAMES_VARS if n in data
                              and _names_list(data[n]) is not None), None)
            b.matrix(k, a, names)
        else:
            b.value(k, v)
    out = []
    for i, (label, aliases, arr) in enumerate(b.cols):
        unit = None
        keys = [_norm_name(label)]
        for al in aliases:
            n, u = split_unit(al)
            unit = unit or u
            keys += [_norm_name(al), _norm_name(n)]
        shown = tuple(al for al in aliases if _norm_name(al) != _norm_name(label)
                      and "values" not in al)
        out.append((Column(label=label, keys=tuple(dict.fromkeys(keys)), unit=unit, position=i,
                           aliases=shown), arr))
    if not out and b.objects:
        raise InputError(f"holds {', '.join(b.objects)[:80]}: {_OBJECT_FIX}", source=src)
    if not out:
        raise InputError("holds no numeric vector: expected variables such as time and strain "
                         "(see docs/identification.md, MATLAB .mat logs)", source=src)
    return out
