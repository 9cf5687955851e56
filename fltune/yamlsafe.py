"""A strict YAML reader for engineering data (robot, model and parameter files).

PyYAML's ``safe_load`` implements YAML 1.1, which reads several spellings that an engineer does not
mean as numbers (``1:30`` is 90, ``0x1F`` is 31, ``017`` is 15, ``yes``/``on`` are true), lets the
last of two equal keys win silently, and expands aliases without bound. This module composes the
node graph with PyYAML, checks it, and only then builds Python objects:

- **numbers**: decimal integers and decimal floats with an optional exponent (``12``, ``-0.5``,
  ``1e-3``, ``2.5E+9``) and ``.inf``/``-.inf``/``.nan``. The YAML 1.1 forms (sexagesimal ``1:30``,
  hex ``0x1F``, octal ``017``/``0o17``, binary ``0b101``, ``1_000``) and the YAML 1.1 booleans
  ``yes/no/on/off`` are refused, unquoted, with the field named (quote them if they are text).
  Integers longer than :data:`MAX_INT_DIGITS` digits are refused (write an exponent).
- **booleans**: ``true``/``false`` only; **null**: ``null``, ``~`` or an empty value. Dates are
  not recognised (they stay text).
- **duplicate keys** in any mapping are refused (line numbers given); merge keys (``<<``) keep
  their meaning (explicit keys override merged ones).
- **bounds**: nesting depth at most :data:`MAX_DEPTH`; at most :data:`MAX_NODES` nodes after alias
  expansion (an "alias bomb" is refused before it is expanded); an alias to a node that contains
  itself is refused.

Every problem raises :class:`fltune.errors.InputError` naming the file and the dotted field.
"""

from __future__ import annotations

import re
import sys
from typing import Any

import yaml
from yaml.nodes import MappingNode, ScalarNode, SequenceNode

from fltune.errors import InputError

__all__ = ["load_yaml_text", "MAX_DEPTH", "MAX_NODES", "MAX_INT_DIGITS", "MAX_SCALAR_CHARS",
           "note_explicit_nulls"]

#: deepest nesting of mappings/sequences accepted (a robot file needs 3; a parameter set 5)
MAX_DEPTH = 64
#: most nodes after alias expansion (a 46 kB parameter set holds ~6000)
MAX_NODES = 200_000
#: longest integer accepted, digits (a binary64 float ends at ~1.8e308)
MAX_INT_DIGITS = 309
#: longest scalar (string or number) accepted, characters
MAX_SCALAR_CHARS = 100_000

_TAG_NULL = "tag:yaml.org,2002:null"
_TAG_BOOL = "tag:yaml.org,2002:bool"
_TAG_INT = "tag:yaml.org,2002:int"
_TAG_FLOAT = "tag:yaml.org,2002:float"
_TAG_STR = "tag:yaml.org,2002:str"
_TAG_MERGE = "tag:yaml.org,2002:merge"

_INT_RE = re.compile(r"^[-+]?(?:0|[1-9][0-9]*)$")
_FLOAT_RE = re.compile(r"^(?:[-+]?(?:\.[0-9]+|(?:0|[1-9][0-9]*)(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                       r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$")
_BOOL_RE = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_NULL_RE = re.compile(r"^(?:~|null|Null|NULL|)$")
#: what YAML 1.1 would have read as a number but fltune does not
_YAML11_NUMBER_RE = re.compile(
    r"^[-+]?(?:0[xX][0-9a-fA-F_]+|0[oO][0-7_]+|0[bB][01_]+"             # hex, octal, binary
    r"|0[0-9_]+(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)?"                       # leading zero: 017 (octal)
    r"|[0-9][0-9_]*(?::[0-5]?[0-9])+(?:\.[0-9_]*)?"                      # sexagesimal 1:30
    r"|[0-9][0-9_]*_[0-9_]*(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)?)$")       # 1_000
_YAML11_BOOL_RE = re.compile(r"^(?:yes|Yes|YES|no|No|NO|on|On|ON|off|Off|OFF)$")
_SURROGATE_RE = re.compile("[\ud800-\udfff]")


class _Resolver(yaml.resolver.BaseResolver):
    """Implicit types: decimal int/float, true/false, null; everything else is a string."""


_Resolver.add_implicit_resolver(_TAG_BOOL, _BOOL_RE, list("tTfF"))
_Resolver.add_implicit_resolver(_TAG_INT, _INT_RE, list("-+0123456789"))
_Resolver.add_implicit_resolver(_TAG_FLOAT, _FLOAT_RE, list("-+0123456789."))
_Resolver.add_implicit_resolver(_TAG_NULL, _NULL_RE, ["~", "n", "N", ""])
_Resolver.add_implicit_resolver(_TAG_MERGE, re.compile(r"^(?:<<)$"), ["<"])


class _Loader(yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser, yaml.composer.Composer,
              yaml.constructor.SafeConstructor, _Resolver):
    """SafeLoader with the strict resolver and a depth-bounded composer."""

    def __init__(self, stream):
        yaml.reader.Reader.__init__(self, stream)
        yaml.scanner.Scanner.__init__(self)
        yaml.parser.Parser.__init__(self)
        yaml.composer.Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        _Resolver.__init__(self)
        self._path: list[str] = []

    def compose_node(self, parent, index):
        if isinstance(parent, MappingNode) and isinstance(index, ScalarNode):
            label = index.value[:40]
        elif isinstance(parent, SequenceNode) and isinstance(index, int):
            label = f"[{index}]"
        else:
            label = ""
        self._path.append(label)
        try:
            if len(self._path) > MAX_DEPTH:
                raise _TooDeep(self.peek_event().start_mark, _join(self._path))
            return super().compose_node(parent, index)
        finally:
            self._path.pop()


def _join(parts: list[str], keep: int = 6) -> str:
    """Dotted path of the first ``keep`` labels (``link.section[0]...`` beyond)."""
    labels = [p for p in parts if p]
    out = ""
    for p in labels[:keep]:
        out += p if p.startswith("[") or not out else f".{p}"
    return out + ("..." if len(labels) > keep else "")


class _TooDeep(Exception):
    def __init__(self, mark, path: str):
        super().__init__()
        self.mark = mark
        self.path = path


def _key_text(node) -> str:
    if isinstance(node, ScalarNode):
        v = node.value
        return v if len(v) <= 40 else v[:37] + "..."
    return "<complex key>"


def _child(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


class _Checker:
    """Walk the composed node graph once: duplicates, YAML 1.1 forms, sizes, cycles, nulls."""

    def __init__(self, source: str):
        self.source = source
        self.size: dict[int, int] = {}      # expanded node count of finished nodes
        self.height: dict[int, int] = {}
        self.open: set[int] = set()
        self.total = 0
        self.nulls: list[str] = []

    def fail(self, path: str, msg: str) -> InputError:
        return InputError(msg, field=path or None, source=self.source)

    def visit(self, node, path: str, depth: int) -> tuple[int, int]:
        nid = id(node)
        if nid in self.open:
            raise self.fail(path, "an alias refers to a node that contains it (a self-referencing "
                                  "alias): the data would be infinite")
        if nid in self.size:                 # an alias to a finished node: count its expansion
            if depth + self.height[nid] > MAX_DEPTH:
                raise self.fail(path, f"nests deeper than {MAX_DEPTH} levels after alias expansion")
            self._count(self.size[nid], path)
            return self.size[nid], self.height[nid]
        if depth > MAX_DEPTH:
            raise self.fail(path, f"nests deeper than {MAX_DEPTH} levels")
        self.open.add(nid)
        size, height = 1, 0
        self._count(1, path)
        if isinstance(node, ScalarNode):
            self._scalar(node, path)
        elif isinstance(node, SequenceNode):
            for i, item in enumerate(node.value):
                s, h = self.visit(item, f"{path}[{i}]", depth + 1)
                size, height = size + s, max(height, h + 1)
        elif isinstance(node, MappingNode):
            seen: dict[tuple[str, str], int] = {}
            for knode, vnode in node.value:
                if knode.tag == _TAG_MERGE:
                    s, h = self.visit(vnode, path, depth + 1)
                    size, height = size + s, max(height, h + 1)
                    continue
                key = _key_text(knode)
                if isinstance(knode, ScalarNode):
                    ident = (knode.tag, knode.value)
                    if ident in seen:
                        raise self.fail(_child(path, key),
                                        f"duplicate key (lines {seen[ident]} and "
                                        f"{knode.start_mark.line + 1}): a key may appear once per "
                                        "mapping; delete one of them")
                    seen[ident] = knode.start_mark.line + 1
                    self._scalar(knode, _child(path, key), is_key=True)
                else:
                    s, _ = self.visit(knode, _child(path, key), depth + 1)
                    size += s
                cp = _child(path, key)
                if isinstance(vnode, ScalarNode) and vnode.tag == _TAG_NULL:
                    self.nulls.append(cp)
                s, h = self.visit(vnode, cp, depth + 1)
                size, height = size + s, max(height, h + 1)
        self.open.discard(nid)
        self.size[nid], self.height[nid] = size, height
        return size, height

    def _count(self, n: int, path: str) -> None:
        self.total += n
        if self.total > MAX_NODES:
            raise self.fail(path, f"expands to more than {MAX_NODES} values through aliases "
                                  "(an alias bomb?); write the data out or use fewer aliases")

    def _scalar(self, node: ScalarNode, path: str, is_key: bool = False) -> None:
        v = node.value
        if len(v) > MAX_SCALAR_CHARS:
            raise self.fail(path, f"a value of {len(v)} characters is longer than the limit of "
                                  f"{MAX_SCALAR_CHARS}")
        if _SURROGATE_RE.search(v):
            raise self.fail(path, "contains a lone UTF-16 surrogate (e.g. \\ud800), which is not a "
                                  "character: write the character itself in UTF-8")
        if node.tag == _TAG_INT and len(v.lstrip("+-")) > MAX_INT_DIGITS:
            raise self.fail(path, f"an integer of {len(v.lstrip('+-'))} digits is out of range "
                                  f"(at most {MAX_INT_DIGITS}); write a decimal with an exponent")
        if node.style is not None or node.tag != _TAG_STR or is_key:
            return
        if _YAML11_NUMBER_RE.match(v):
            raise self.fail(path, f"must be a decimal number (e.g. 90, -0.5, 1.5e3), got {v!r}: "
                                  "YAML 1.1 forms (sexagesimal 1:30, hex 0x1F, octal 017 or any "
                                  "leading zero, binary, 1_000) are not read as numbers; quote it "
                                  "if it is text")
        if _YAML11_BOOL_RE.match(v):
            raise self.fail(path, f"got {v!r}, a YAML 1.1 boolean: write true or false (or quote "
                                  "it if it is text)")


def load_yaml_text(text: str, source: str) -> tuple[Any, list[str]]:
    """Parse YAML text with the strict rules of this module.

    Parameters
    ----------
    text : str
        The document (one document; an empty text gives None).
    source : str
        File name for messages.

    Returns
    -------
    data : Any
        The plain Python value (dict, list, str, int, float, bool, None).
    null_paths : list of str
        Dotted paths of mapping values written as an explicit null (``null``, ``~`` or empty).

    Raises
    ------
    InputError
        Not valid YAML (line and column given), or one of the rules above broken (field named).
    """
    loader = _Loader(text)
    try:
        try:
            node = loader.get_single_node()
        except _TooDeep as exc:
            raise InputError(f"nests deeper than {MAX_DEPTH} levels at line {exc.mark.line + 1}",
                             field=exc.path or None, source=source) from None
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise InputError(f"not valid YAML{where}: {problem}", source=source) from None
        if node is None:
            return None, []
        checker = _Checker(source)
        checker.visit(node, "", 0)
        try:
            data = loader.construct_document(node)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}" if mark is not None else ""
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise InputError(f"not valid YAML{where}: {problem}", source=source) from None
        except ValueError as exc:  # e.g. an int beyond the interpreter's digit limit
            raise InputError(f"not readable YAML: {exc}", source=source) from None
        return data, checker.nulls
    finally:
        loader.dispose()


_REPORTED: set[tuple[str, tuple[str, ...]]] = set()


def note_explicit_nulls(source: str, paths: list[str], meaning: str) -> None:
    """Say once on stderr which fields were written as null and what that means.

    Parameters
    ----------
    source : str
        File name.
    paths : list of str
        Dotted fields written as an explicit null.
    meaning : str
        What null means there (e.g. "the default applies; a requirement is disabled").
    """
    if not paths:
        return
    key = (source, tuple(paths))
    if key in _REPORTED:
        return
    _REPORTED.add(key)
    shown = ", ".join(paths[:8]) + (f" and {len(paths) - 8} more" if len(paths) > 8 else "")
    sys.stderr.write(f"fltune: note: {source}: null given for {shown}: {meaning}\n")
