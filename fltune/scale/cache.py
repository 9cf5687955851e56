"""Per-point result cache: one JSON file per finished point, named by the point's input hash.

Each row is written atomically (temporary file + rename, :func:`fltune.fileio.atomic_write_text`) the
moment its point finishes, so an interrupted sweep loses nothing that finished and ``--resume`` skips
it. Rows are stored with Python's JSON (``Infinity``/``NaN`` kept as numbers), so a cached row is
equal to a freshly computed one. Rows with ``status: failed`` (a crash, a lost worker) are not
cached: a resumed sweep runs them again.
"""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["SweepCache", "CACHE_SCHEMA"]

CACHE_SCHEMA = "fltune-sweep-point/1"


class SweepCache:
    """Rows by point hash in ``directory`` (created on the first write)."""

    def __init__(self, directory):
        self.directory = Path(directory)

    def path(self, key: str) -> Path:
        return self.directory / f"{key}.json"

    def get(self, key: str) -> dict | None:
        """The cached result columns (the row without its axis columns), or None when absent or
        unreadable (then the point simply runs again). The caller puts the current axis values in
        front: the same point may be reached from a sweep with other axes (an axis added whose value
        equals the base robot's)."""
        p = self.path(key)
        try:
            data = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if not isinstance(data, dict) or data.get("schema") != CACHE_SCHEMA or data.get("key") != key:
            return None
        row = data.get("row")
        if not isinstance(row, dict):
            return None
        axes = data.get("axes") or []
        return {k: v for k, v in row.items() if k not in axes}

    def put(self, key: str, row: dict, axes=()) -> bool:
        """Store a finished row (not a failed one); ``axes`` names its axis columns. Returns whether
        it was written."""
        if row.get("status") == "failed":
            return False
        from fltune.fileio import atomic_write_text
        text = json.dumps({"schema": CACHE_SCHEMA, "key": key, "axes": list(axes), "row": row},
                          allow_nan=True)
        atomic_write_text(self.path(key), text + "\n")
        return True

    def __len__(self) -> int:
        return len(list(self.directory.glob("*.json"))) if self.directory.is_dir() else 0
