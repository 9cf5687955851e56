"""CSV logs as scopes and DAQs write them: separator, decimal mark, metadata block, header row.

The rule (explicit, no guessing)
--------------------------------
The first :data:`SNIFF_MAX_LINES` lines (at most :data:`SNIFF_MAX_CHARS` characters) are split
with each candidate separator (tab, ``;``, ``,``). A *data row* has at least two cells, every
cell (trailing empty cells dropped) a number: ``1.5``, ``-2e-3``, or with ``;``/tab separators
also ``1,5``. The data block starts at the first of :data:`BLOCK_ROWS` consecutive data rows with
the same number of cells (if no separator gives such a block, rows with at least two numeric cells
and the same numeric/text pattern count, for logs with a text column). The separator is the one
whose data block starts first (a tie is refused). The header row is the nearest row above the data block whose cells are all
non-numeric; if that row is a *units row* (every cell a unit: ``s``, ``[ms]``, ``(ue)``), the row
above it is the header and the units row gives the units. Everything above the header is the
metadata block and is not parsed. Every row after the header is data and is parsed strictly.
A file without any such row has no header: its columns answer to ``#1``, ``#2``, ... only.

Decimal mark: with ``,`` as separator only ``.``; a decimal comma there is ambiguous and refused.
With ``;`` or tab, the first cell with a ``.`` or a ``,`` fixes the mark for the file; a cell with
the other mark is refused (``1.234`` after ``0,5`` could be a thousands separator). Thousands
separators are not supported.

Line numbers in every message are file lines (the first line is line 1).
"""

from __future__ import annotations

import codecs
import csv
import math
import re
from array import array
from dataclasses import dataclass
from itertools import chain

import numpy as np

from fltune.errors import InputError
from fltune.ident.columns import Column, _norm_name, is_unit_token, split_unit

__all__ = ["CsvLayout", "sniff_layout", "read_csv_table", "SNIFF_MAX_LINES", "SNIFF_MAX_CHARS",
           "BLOCK_ROWS"]

SNIFF_MAX_LINES = 2000
SNIFF_MAX_CHARS = 1 << 20
BLOCK_ROWS = 3
SEPARATORS = ("\t", ";", ",")
_SEP_NAME = {"\t": "tab", ";": "';'", ",": "','"}
_POINT_RE = re.compile(r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$")
_COMMA_RE = re.compile(r"^[-+]?(?:[0-9]+,?[0-9]*|,[0-9]+)(?:[eE][-+]?[0-9]+)?$")
_NONFINITE = {"inf", "infinity", "nan"}


@dataclass(frozen=True)
class CsvLayout:
    """Where the table of a CSV log is: separator, header line, units, first data line."""
    separator: str
    header_line: int                  # 1-based file line of the header row
    names: tuple[str, ...]            # header cells as written
    units: tuple[str | None, ...]     # per column: from the units row or the header cell
    last_header_line: int             # header line, or the units row's line
    n_data_cells: int

    def columns(self) -> list[Column]:
        cols = []
        for i, (raw, unit) in enumerate(zip(self.names, self.units)):
            base, _ = split_unit(raw)
            keys = tuple(k for k in dict.fromkeys((_norm_name(raw), _norm_name(base))) if k)
            cols.append(Column(label=raw.strip() or f"#{i + 1}", keys=keys, unit=unit, position=i,
                               number=i + 1))
        return cols


def _is_num(cell: str, sep: str) -> bool:
    c = cell.strip()
    return bool(_POINT_RE.match(c) or _COMMA_RE.match(c)) or c.lower().lstrip("+-") in _NONFINITE


def _cells(line: str, sep: str) -> list[str] | None:
    try:
        row = next(csv.reader([line], delimiter=sep, strict=True), [])
    except csv.Error:
        return None
    while row and not row[-1].strip():
        row.pop()
    return row


def _pattern(r, sep):
    return tuple(_is_num(c, sep) for c in r)


def _is_data(r, sep, relaxed: bool) -> bool:
    if not r or len(r) < 2:
        return False
    p = _pattern(r, sep)
    return all(p) if not relaxed else sum(p) >= 2


def _data_start(rows: list[list[str] | None], sep: str, at_eof: bool, relaxed: bool = False):
    """Index of the first data block and its cell count, or None.

    ``relaxed``: a data row needs only 2 numeric cells (a text column such as a status), and the
    rows of the block share the same numeric/text pattern.
    """
    n_rows = len(rows)
    for i in range(n_rows):
        r = rows[i]
        if not _is_data(r, sep, relaxed):
            continue
        n, run, j, pat = len(r), 0, i, _pattern(r, sep)
        while j < n_rows and run < BLOCK_ROWS:
            rj = rows[j]
            if rj is not None and len(rj) == 0:
                j += 1
                continue  # blank line
            if rj is None or len(rj) != n or _pattern(rj, sep) != pat:
                break
            run += 1
            j += 1
        if run >= BLOCK_ROWS or (at_eof and j >= n_rows):
            return i, n
    return None


def sniff_layout(lines: list[str], src: str, at_eof: bool) -> CsvLayout:
    """Find separator, header row and units of a CSV log from its first lines (module rule)."""
    if not any(line.strip() for line in lines):
        raise InputError("empty file, expected a CSV header row such as 'time,strain'", source=src)
    found = {}
    split = {}
    for sep in SEPARATORS:
        rows = [_cells(line, sep) if line.strip() else [] for line in lines]
        split[sep] = rows
        d = _data_start(rows, sep, at_eof)
        if d is not None:
            found[sep] = d
    if not found:          # no all-numeric block: allow text columns (a status, a date)
        for sep in SEPARATORS:
            d = _data_start(split[sep], sep, at_eof, relaxed=True)
            if d is not None:
                found[sep] = d
    if not found:
        # no block of numbers: the legacy layout (',' and a header on the first non-blank line),
        # so that the strict parser names the first bad cell and its line
        rows = split[","]
        h = next(i for i, r in enumerate(rows) if r)
        names = tuple(rows[h])
        return CsvLayout(",", h + 1, names, tuple(split_unit(n)[1] for n in names), h + 1,
                         len(names))
    first = min(s for s, _ in found.values())
    seps = [s for s in SEPARATORS if s in found and found[s][0] == first]
    if len(seps) > 1:
        raise InputError(f"the data rows from line {first + 1} read as numbers with more than one "
                         f"separator ({', '.join(_SEP_NAME[s] for s in seps)}): refusing to guess;"
                         " export with one separator and '.' decimals", field="row", source=src)
    sep = seps[0]
    start, n = found[sep]
    rows = split[sep]
    k = start - 1
    while k >= 0 and (not rows[k] or any(_is_num(c, sep) for c in rows[k] if c.strip())
                      or rows[k] is None):
        k -= 1
    if k < 0:
        # no header row: the columns answer to their numbers only ('#1', '#2', ...)
        return CsvLayout(sep, start + 1, ("",) * n, (None,) * n, start, n)
    header, units_row = k, None
    if all(is_unit_token(c) for c in rows[k]):
        p = k - 1
        while p >= 0 and rows[p] is not None and not rows[p]:
            p -= 1
        if p >= 0 and rows[p] and not any(_is_num(c, sep) for c in rows[p] if c.strip()):
            header, units_row = p, k
    names = list(rows[header])
    if len(names) < n:
        hint = (" (a decimal comma with ',' between columns is ambiguous: export with ';' or tab "
                "as the separator, or '.' as the decimal mark)" if sep == "," else "")
        raise InputError(f"{n} values per row from line {start + 1} but the header (line "
                         f"{header + 1}) has {len(names)} columns{hint}", field="row", source=src)
    units = []
    for i, name in enumerate(names):
        u = split_unit(name)[1]
        if units_row is not None and i < len(rows[units_row]):
            cell = rows[units_row][i].strip()
            if cell:
                u = cell[1:-1].strip() if (cell[0], cell[-1]) in (("[", "]"), ("(", ")")) else cell
                u = u or None
        units.append(u)
    last = units_row if units_row is not None else header
    return CsvLayout(sep, header + 1, tuple(names), tuple(units), last + 1, n)


def _open_text(path, src):
    try:
        with open(path, "rb") as fb:
            bom = fb.read(4)
    except OSError as exc:
        raise InputError(f"cannot read file ({exc.__class__.__name__}: {exc.strerror or exc})",
                         source=src) from None
    enc = "utf-16" if bom[:2] in (codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE) else "utf-8-sig"
    try:
        return open(path, "r", encoding=enc, newline="")
    except OSError as exc:
        raise InputError(f"cannot read file ({exc.__class__.__name__}: {exc.strerror or exc})",
                         source=src) from None


def read_csv_table(path, src: str, select, max_line_chars: int, max_rows: int):
    """Read a CSV log: layout, then the selected columns, streamed and bounded.

    Parameters
    ----------
    path : str or Path
    src : str
        File name for messages.
    select : callable
        ``select(columns: list[Column]) -> dict[str, Column]``: resolves the wanted columns
        (raises the missing-column errors).
    max_line_chars, max_rows : int
        Bounds of a line and of the number of data rows.

    Returns
    -------
    (dict name -> ndarray, ndarray of file line numbers, CsvLayout)
    """
    with _open_text(path, src) as fh:
        def lines():
            for k, line in enumerate(fh, start=1):
                if len(line) > max_line_chars:
                    raise InputError(f"line {k} is longer than {max_line_chars} characters (a log "
                                     "row holds a few numbers): a corrupt or non-CSV file",
                                     field="row", source=src)
                yield line
        try:
            gen = lines()
            sample, chars, at_eof = [], 0, False
            while len(sample) < SNIFF_MAX_LINES and chars < SNIFF_MAX_CHARS:
                try:
                    line = next(gen)
                except StopIteration:
                    at_eof = True
                    break
                sample.append(line)
                chars += len(line)
            layout = sniff_layout(sample, src, at_eof)
            wanted = select(layout.columns())
            return _stream(chain(sample[layout.header_line - 1:], gen), layout, wanted, src,
                           max_rows) + (layout,)
        except UnicodeDecodeError as exc:
            raise InputError(f"is not UTF-8 text (byte {exc.start}: {exc.reason})",
                             source=src) from None


def _parse(cell: str, sep: str, mark: list, lineno: int, name: str, src: str) -> float:
    c = cell.strip()
    if _POINT_RE.match(c):
        if "." in c:
            if mark[0] == ",":
                raise InputError(f"'.' as decimal mark at line {lineno}, got {c!r}, but the file "
                                 f"uses ',' (line {mark[1]}): a thousands separator? refusing to "
                                 "guess", field=name, source=src)
            if mark[0] is None:
                mark[:] = [".", lineno]
        v = float(c)
    elif "," in c and _COMMA_RE.match(c):
        if sep == ",":
            raise InputError(f"decimal comma at line {lineno}, got {c!r}, with ',' also between "
                             "columns: ambiguous; export with ';' or tab as the separator, or '.' "
                             "as the decimal mark", field=name, source=src)
        if mark[0] == ".":
            raise InputError(f"',' as decimal mark at line {lineno}, got {c!r}, but the file uses "
                             f"'.' (line {mark[1]}): a thousands separator? refusing to guess",
                             field=name, source=src)
        if mark[0] is None:
            mark[:] = [",", lineno]
        v = float(c.replace(",", "."))
    else:
        shown = c if len(c) <= 40 else c[:37] + "..."
        what = "must be finite" if c.lower().lstrip("+-") in _NONFINITE else "not a decimal number"
        raise InputError(f"{what} at line {lineno}, got {shown!r}", field=name, source=src)
    if not math.isfinite(v):
        raise InputError(f"must be finite, got {c[:40]} at line {lineno}", field=name, source=src)
    return v


def _stream(line_iter, layout: CsvLayout, wanted: dict, src: str, max_rows: int):
    offset = layout.header_line - 1
    rows = csv.reader(line_iter, delimiter=layout.separator, strict=True)
    width = len(layout.names)
    data = {q: array("d") for q in wanted}
    where = array("l")
    mark: list = [".", 0] if layout.separator == "," else [None, 0]
    fast = [(q, col.position, col.label) for q, col in wanted.items()]
    n_rows = 0
    try:
        for row in rows:
            lineno = rows.line_num + offset
            if lineno <= layout.last_header_line:
                continue
            if not row or not "".join(row).strip():
                continue
            if len(row) == 1 and row[0].strip() == "EOF":
                continue          # TwinCAT Scope's optional end-of-file tag
            n_rows += 1
            if n_rows > max_rows:
                raise InputError(f"more than {max_rows} samples (the limit of a log): decimate or "
                                 "cut the log", field="row", source=src)
            if len(row) > width and any(cell.strip() for cell in row[width:]):
                hint = (" (decimal comma? use '.' for decimals and ',' between columns)"
                        if layout.separator == "," else "")
                raise InputError(f"{len(row)} values at line {lineno} but the header has {width} "
                                 f"columns, got {layout.separator.join(row)[:80]!r}{hint}",
                                 field="row", source=src)
            for q, j, label in fast:
                c = row[j].strip() if j < len(row) else ""
                if mark[0] == "." and _POINT_RE.match(c):      # the common case, inline
                    v = float(c)
                    if not math.isfinite(v):
                        raise InputError(f"must be finite, got {c[:40]} at line {lineno}",
                                         field=label, source=src)
                else:
                    v = _parse(c, layout.separator, mark, lineno, label, src)
                data[q].append(v)
            where.append(lineno)
    except csv.Error as exc:
        raise InputError(f"malformed CSV at line {rows.line_num + offset}: {exc} (an unterminated "
                         f"quote, a NUL byte or a cell longer than {csv.field_size_limit()} "
                         "characters)", field="row", source=src) from None
    arrays = {q: np.frombuffer(v, dtype=float).copy() if len(v) else np.zeros(0)
              for q, v in data.items()}
    return arrays, np.frombuffer(where, dtype=np.int64).copy() if len(where) else np.zeros(0, int)
