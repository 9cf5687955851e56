"""Free text that may reach generated files (C header comments, ROS 2 / YAML / JSON outputs).

A robot ``name`` is copied into the comment at the top of ``fltune_params.h``; ``filter.discretisation``
and ``filter.method`` likewise. Text that could close the comment or open a string, a directive or a
trigraph is refused where it enters (robot file, parameter set), so that nothing downstream has to
trust it:

- :func:`name_problem` (names): one line, printable, without ``/*``, ``*/``, ``//``, ``??``
  (trigraphs), backslash, double quote or backtick;
- :func:`label_problem` (method labels): an allow-list ``[A-Za-z0-9 _.,:;=()'[]+-]``;
- :func:`text_problem` (free descriptions): printable (newlines and tabs allowed), no control,
  bidi-override or surrogate characters.

Each returns None for acceptable text, else what is wrong (for an InputError naming the field).
"""

from __future__ import annotations

import re

__all__ = ["name_problem", "label_problem", "text_problem", "FORBIDDEN_IN_NAMES", "MAX_NAME_CHARS"]

#: sequences that end a C comment, start one, form a trigraph, escape or quote
FORBIDDEN_IN_NAMES = ("/*", "*/", "//", "??", "\\", '"', "`")
MAX_NAME_CHARS = 200
_CONTROL_RE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069"
                         "\ud800-\udfff\ufeff]")
_LABEL_RE = re.compile(r"^[A-Za-z0-9 _.,:;=()'\[\]+\-]{1,300}$")


def text_problem(s: str) -> str | None:
    """Problem of a free text (newlines allowed), or None."""
    m = _CONTROL_RE.search(s)
    if m:
        return (f"must be printable text (no control, bidi-override or surrogate characters), got "
                f"U+{ord(m.group(0)):04X} at position {m.start()}")
    return None


def name_problem(s: str) -> str | None:
    """Problem of a name that reaches generated code (one printable line, no C escapes), or None."""
    if len(s) > MAX_NAME_CHARS:
        return f"must be at most {MAX_NAME_CHARS} characters, got {len(s)}"
    if "\n" in s or "\r" in s or "\t" in s:
        return "must be one line (no newline or tab)"
    p = text_problem(s)
    if p:
        return p
    for seq in FORBIDDEN_IN_NAMES:
        if seq in s:
            return (f"must not contain {seq!r} (it would end or open a comment, a string or a "
                    "trigraph in the generated C header); use letters, digits, spaces and -_.,:()")
    return None


def label_problem(s: str) -> str | None:
    """Problem of a method label (allow-list of characters), or None."""
    if not _LABEL_RE.match(s):
        return ("must use only letters, digits, spaces and _.,:;=()'[]+- (at most 300), got "
                f"{s[:40]!r}")
    return None
