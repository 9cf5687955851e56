"""Every measured figure in the docs is one a test or a benchmark prints (issue 17, docs).

The manifest ``docs/figures.yaml`` lists each quoted figure: its page, the exact text as quoted, the
node (``tests/...::test_x``) that prints it, and its kind:

- ``computed``: a deterministic result (design on a bundled recipe: K_s, margins, band edges, modal
  frequencies, ...). :func:`test_computed_figures_match_the_docs` recomputes it from ``value`` (a
  Python expression over the providers below), prints it, and compares it with the number in the
  docs' text at the docs' rounding, so a page goes stale the day the number changes;
- ``measured``: a time or a rate that an opt-in benchmark prints. Only the node and the printed
  ``label`` are checked (the values move with the machine: whoever re-runs the benchmark updates the
  text; the entry is keyed by its row or sentence, not by the value);
- ``simulated``: a deterministic verify result (a joint speed, a tip error, a claim's percentage) too
  slow for the default run: ``tests/benchmarks/bench_docs_figures.py`` runs ``fltune tune`` once,
  evaluates ``value`` on its outputs and compares like ``computed``; here only the expression's
  names are checked.

:func:`test_no_unlisted_figures` scans the pages for numbers with units that are neither in the
manifest nor exempt. The scanner's rules are in docs/developer-guide.md, "Figures in the docs".
"""

from __future__ import annotations

import ast
import math
import re
from functools import lru_cache
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
MANIFEST = REPO / "docs" / "figures.yaml"
PAGES = sorted([REPO / "README.md", *(REPO / "docs").glob("*.md")])
KINDS = ("computed", "measured", "simulated")
#: the opt-in benchmark that recomputes the simulated figures
SIMULATED_NODE = "tests/benchmarks/bench_docs_figures.py::test_simulated_figures_match_the_docs"

# ------------------------------------------------------------------------------------------ scanner
#: units that make a number a figure (longest first inside the alternation)
UNITS = (r"samples/s|runs/s|instructions|instr/step|tests|samples|kHz|MHz|Hz|dB|deg|rad/s\^2|rad/s|"
         r"rad|mrad|N\s?m|N|kg\s?m\^2|kg|mm|µm|um|cm|m/m|m|ms|µs|us|ns|min|s|%|MB|KiB|kB|GB|"
         r"µε|ue|V|mV|A|mA|x|×")
NUMBER = r"[-+−]?\d+(?:\.\d+)?(?:e[-+−]?\d+)?"
FIGURE = re.compile(rf"(?<![\w.\-+/^]){NUMBER}(?:\s?(?:-|–|\.\.)\s?{NUMBER})?\s?(?:{UNITS})(?![\w/^])")
#: a number right after a comparison is a limit or a requirement (``PM >= 45 deg``), not a result
COMPARED = re.compile(r"(?:<=|>=|≤|≥|<|>|±|\+-|\+/-)\s*$")
_CODE = re.compile(r"`[^`]*`")
_MATH = re.compile(r"\$[^$]*\$|\\\([^)]*\\\)")
_LINK = re.compile(r"\]\([^)]*\)")
_COMMENT = re.compile(r"<!--.*?-->")


def prose_lines(text: str):
    """(line number, line) of the prose: fenced code blocks dropped; code spans, math, link targets
    and HTML comments blanked (same length, so columns stay)."""
    fence = False
    for i, line in enumerate(text.splitlines(), 1):
        if line.lstrip().startswith(("```", "~~~")):
            fence = not fence
            continue
        if fence:
            continue
        for pat in (_CODE, _MATH, _LINK, _COMMENT):
            line = pat.sub(lambda m: " " * len(m.group(0)), line)
        yield i, line


def figures_in(text: str):
    """(line, column, figure text) of every number with a unit in the prose of ``text``."""
    for i, line in prose_lines(text):
        for m in FIGURE.finditer(line):
            yield i, m.start(), m.group(0)


# ---------------------------------------------------------------------------------------- manifest
@lru_cache(maxsize=1)
def manifest() -> dict:
    return yaml.safe_load(MANIFEST.read_text(encoding="utf-8"))


def entries(kind: str | None = None) -> list[dict]:
    return [e for e in manifest()["figures"] if kind is None or e["kind"] == kind]


def page_text(page: str) -> str:
    return (REPO / page).read_text(encoding="utf-8")


def _id(e: dict) -> str:
    return f"{e['page']}: {e['text'][:60]}"


def test_manifest_is_well_formed():
    m = manifest()
    assert {k for k in m if not k.startswith("x-")} <= {"figures", "exempt", "unaudited"}, set(m)
    for e in m["figures"]:
        assert {"page", "text", "node", "kind"} <= set(e), e
        assert e["kind"] in KINDS, e
        if e["kind"] in ("computed", "simulated"):
            assert "value" in e, e
            compile(e["value"], "<figures.yaml>", "eval")
        else:
            assert "label" in e, e
        if e["kind"] == "simulated":
            assert e["node"] == SIMULATED_NODE, e
            names = {n.id for n in ast.walk(ast.parse(e["value"], mode="eval")) if isinstance(n, ast.Name)}
            assert names <= {"checks", "metrics", "summary", "claim", "sensitivity", "corner", "auto_checks",
                             "auto_metrics", "math", "min", "max", "abs"}, e
    for x in m.get("exempt", []):
        assert {"class", "reason", "pages"} <= set(x) and x["reason"].strip(), x
        assert set(x) <= {"class", "reason", "pages", "texts", "sections"}, x
        assert x.get("texts") or x.get("sections"), x
    for u in m.get("unaudited", []):
        assert {"page", "reason"} <= set(u), u
    documented = {str(p.relative_to(REPO)) for p in PAGES}
    for page in {e["page"] for e in m["figures"]} | {u["page"] for u in m.get("unaudited", [])}:
        assert page in documented, page


@pytest.mark.parametrize("e", entries(), ids=_id)
def test_figure_text_is_on_its_page(e):
    """(a) the text as quoted appears on the page (whitespace runs and line breaks are one space)."""
    assert _squash(e["text"]) in _squash(page_text(e["page"])), \
        f"{e['page']} no longer says {e['text']!r}: update docs/figures.yaml or the page"


def _squash(s: str) -> str:
    return " ".join(s.split())


@lru_cache(maxsize=None)
def _module_source(path: str) -> tuple[str, frozenset]:
    src = (REPO / path).read_text(encoding="utf-8")
    names = frozenset(n.name for n in ast.walk(ast.parse(src))
                      if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)))
    return src, names


@pytest.mark.parametrize("e", entries(), ids=_id)
def test_figure_node_exists_and_prints_it(e):
    """(b) the node names an existing test function; a benchmark's module prints the entry's label."""
    path, _, name = e["node"].partition("::")
    name = name.split("[")[0].split("::")[-1]
    assert path.startswith("tests/") and (REPO / path).is_file(), e["node"]
    src, names = _module_source(path)
    assert name.startswith("test") and name in names, f"{e['node']}: no function {name}"
    if e["kind"] == "measured":
        assert "print(" in src, f"{path} prints nothing"
        assert e["label"] in src, f"{path} does not print the label {e['label']!r}"


# ---------------------------------------------------------------------------------------- providers
class _Providers(dict):
    """Values the ``computed`` expressions may name, built on first use and kept for the module."""

    builders: dict = {}

    def __missing__(self, key):
        if key not in self.builders:
            raise KeyError(f"unknown provider {key!r}; known: {sorted(self.builders)}")
        self[key] = self.builders[key]()
        return self[key]


def _provider(fn):
    _Providers.builders[fn.__name__] = fn
    return fn


def _recipe(name: str):
    from fltune.robot import load_robot
    return load_robot(REPO / "recipes" / f"{name}.yaml")


@_provider
def robot():
    """The paper recipe (recipes/paper-al-beam.yaml), loaded."""
    return _recipe("paper-al-beam")


@_provider
def model():
    """``fltune identify recipes/paper-al-beam.yaml``: the model file's dict."""
    from fltune.model import build_model
    return build_model(_recipe("paper-al-beam")).to_dict()


@_provider
def recipe():
    """``recipe(name)``: ``recipes/<name>.yaml``, loaded (a Robot)."""
    return lru_cache(maxsize=None)(_recipe)


@_provider
def identified():
    """``identified(name, n_modes=3)``: ``fltune identify recipes/<name>.yaml --modes N``, the model dict."""
    @lru_cache(maxsize=None)
    def build(name: str, n_modes: int = 3):
        from fltune.model import build_model
        return build_model(_recipe(name), n_modes=n_modes).to_dict()
    return build


@_provider
def build():
    """``build(robot, n_modes=3)``: the model dict of a (modified) Robot, e.g. ``robot.with_payload_mass(m)``."""
    def _build(robot, n_modes: int = 3):
        from fltune.model import build_model
        return build_model(robot, n_modes=n_modes).to_dict()
    return _build


@_provider
def ringdown_fit():
    """``fltune identify recipes/paper-al-beam.yaml --strain-log recipes/logs/paper-al-beam-ringdown.csv``:
    the fitted modes, ``[(frequency Hz, damping ratio), ...]``."""
    from fltune.ident import identify_from_logs
    from fltune.ident.logs import read_strain_log
    _, rep = identify_from_logs(_recipe("paper-al-beam"), _paper_model(),
                                strain_log=read_strain_log(REPO / "recipes" / "logs" / "paper-al-beam-ringdown.csv"))
    return [(m["frequency_hz"], m["damping_ratio"]) for m in rep["strain_log"]["fit"]["modes"]]


@_provider
def motor_fit():
    """The motor fit of ``recipes/logs/paper-al-beam-motor.csv``: ``(J kg m^2, b N m s/rad, Fc N m)``."""
    from fltune.ident.logs import read_motor_log
    from fltune.ident.motor_fit import fit_motor
    log = read_motor_log(REPO / "recipes" / "logs" / "paper-al-beam-motor.csv")
    f = fit_motor(log.t, log.angle, log.torque, gravity_term=_recipe("paper-al-beam").gravity_m_s2 != 0.0)
    return f.inertia_kg_m2, f.viscous_nm_s_rad, f.coulomb_nm


@_provider
def motor_fit_flipped_r2():
    """R^2 of the motor fit of ``recipes/logs/paper-al-beam-motor.csv`` with its torque sign flipped
    (the ``motor.r_squared`` gate's example in docs/identification.md)."""
    from fltune.ident.logs import read_motor_log
    from fltune.ident.motor_fit import fit_motor
    log = read_motor_log(REPO / "recipes" / "logs" / "paper-al-beam-motor.csv")
    return fit_motor(log.t, log.angle, -log.torque,
                     gravity_term=_recipe("paper-al-beam").gravity_m_s2 != 0.0).r_squared


@_provider
def paper():
    """``fltune design recipes/paper-al-beam.yaml`` (defaults): the parameter set."""
    from fltune.stages.design import design
    return design(_paper_model()).params


@_provider
def paper_auto():
    """``fltune design recipes/paper-al-beam.yaml --pid auto``: the parameter set."""
    from fltune.stages.design import design
    return design(_paper_model(), pid="auto").params


@_provider
def paper_one():
    """``fltune design recipes/paper-al-beam.yaml --payload-points 1``: the parameter set."""
    from fltune.stages.design import design
    return design(_paper_model(), payload_points=1).params


@_provider
def paper_keep():
    """``fltune design recipes/paper-al-beam.yaml --keep-strain-gain`` (the recipe's K_s = 3500)."""
    from fltune.stages.design import design
    return design(_paper_model(), keep_strain_gain=True).params


@lru_cache(maxsize=1)
def _paper_model():
    from fltune.model import build_model
    return build_model(_recipe("paper-al-beam"))


_P = _Providers()


def decimals(number: str) -> int:
    """Digits after the decimal point of a number as written (``"6.565"`` -> 3; ``"1e-6"`` -> 6)."""
    m = re.fullmatch(r"[-+−]?(\d+)(?:\.(\d+))?(?:e([-+−]?\d+))?", number)
    assert m, number
    frac = len(m.group(2) or "")
    exp = int((m.group(3) or "0").replace("−", "-"))
    return frac - exp


def quoted_number(e: dict) -> str:
    """The number an entry quotes: ``number`` when given, else the first number in its text."""
    if "number" in e:
        assert e["number"] in e["text"], e
        return str(e["number"])
    m = re.search(rf"(?<![\w.]){NUMBER}", e["text"])
    assert m, e
    return m.group(0)


def agrees(value: float, number: str) -> bool:
    """``value`` written at the precision of ``number`` gives ``number`` (half a unit of its last digit)."""
    q = float(number.replace("−", "-"))
    half = 0.5 * 10.0 ** (-decimals(number))
    return math.isfinite(value) and abs(value - q) <= half * (1 + 1e-9) + 1e-12 * abs(q)


@pytest.mark.parametrize("e", entries("computed"), ids=_id)
def test_computed_figures_match_the_docs(e):
    """(c) recompute, print, and compare at the docs' rounding (``pytest -s`` shows every figure)."""
    value = float(eval(e["value"], {"math": math, "min": min, "max": max, "abs": abs, "len": len,
                                    "zip": zip, "float": float}, _P))
    number = quoted_number(e)
    print(f"{e['page']}: {e['text']!r} -> {value:.6g}")
    assert agrees(value, number), \
        f"{e['page']} quotes {number} in {e['text']!r}; {e['value']} is now {value:.6g}"


# ------------------------------------------------------------------------------------------ the scan
def _pattern(text: str) -> re.Pattern:
    """The quoted text as a regex in which any whitespace run (a line break too) matches any other."""
    return re.compile(r"\s+".join(re.escape(w) for w in text.split()))


def _covered(page: str, text: str) -> list[tuple[int, int, bool]]:
    """(start, end, whole lines) offsets the manifest covers on ``page``: a computed entry covers its
    own text; a measured entry the whole lines its text is on (a table row, the sentence's lines)."""
    spans = []
    for e in entries():
        if e["page"] == page:
            for m in _pattern(e["text"]).finditer(text):
                if e["kind"] == "measured":
                    a = text.rfind("\n", 0, m.start()) + 1
                    b = text.find("\n", m.end())
                    spans.append((a, len(text) if b < 0 else b))
                else:
                    spans.append((m.start(), m.end()))
    return spans


def unlisted(page: str) -> list[str]:
    """Figures on ``page`` that no manifest entry covers, no exemption lists and no comparison
    precedes: ``"page:line: figure | context"``."""
    text = page_text(page)
    lines = text.splitlines(keepends=True)
    offsets = [0]
    for ln in lines:
        offsets.append(offsets[-1] + len(ln))
    spans = _covered(page, text)
    exempt, sections = set(), set()
    for x in manifest().get("exempt", []):
        if x["pages"] == "*" or page in x["pages"]:
            exempt |= {_squash(t) for t in x.get("texts", [])}
            sections |= set(x.get("sections", []))
    heading = _headings(lines)
    out = []
    for i, col, fig in figures_in(text):
        raw = lines[i - 1]
        if COMPARED.search(raw[:col]) or _squash(fig) in exempt or heading[i - 1] & sections:
            continue
        at = offsets[i - 1] + col
        if any(a <= at < b for a, b in spans):
            continue
        out.append(f"{page}:{i}: {fig} | {raw.strip()[:110]}")
    return out


def _headings(lines: list[str]) -> list[set]:
    """For each line, the titles of the headings it sits under (its section and the enclosing ones)."""
    stack: list[tuple[int, str]] = []
    out, fence = [], False
    for ln in lines:
        if ln.lstrip().startswith(("```", "~~~")):
            fence = not fence
        m = None if fence else re.match(r"(#{1,6})\s+(.*?)\s*#*\s*$", ln)
        if m:
            level = len(m.group(1))
            stack = [(lv, t) for lv, t in stack if lv < level] + [(level, m.group(2))]
        out.append({t for _, t in stack})
    return out


AUDITED = [str(p.relative_to(REPO)) for p in PAGES]


@pytest.mark.parametrize("page", AUDITED)
def test_no_unlisted_figures(page):
    """(d) every number with a unit on an audited page is in the manifest or exempt."""
    pending = {u["page"]: u["reason"] for u in manifest().get("unaudited", [])}
    found = unlisted(page)
    if page in pending:
        pytest.skip(f"{page}: not audited yet ({len(found)} figures unlisted): {pending[page]}")
    assert not found, "figures no test or benchmark prints (add them to docs/figures.yaml, exempt " \
                      "them with a reason, or remove them):\n" + "\n".join(found)


# ------------------------------------------------------------------------------- the scanner itself
def test_scanner_finds_figures_and_skips_code_math_and_limits():
    text = ("The first mode is 6.565 Hz and K_s ~ 699; speed 213x real time, 645 tests.\n"
            "```\nfirst mode 9.99 Hz\n```\n"
            "`--human-band-hz 2.3 Hz` and $f = 5 Hz$ and [a](x-3-s.md) <!-- 7 s -->\n"
            "PM >= 45 deg, GM > 6 dB, within ±2 mm; the band is 3.5-14.1 Hz.\n")
    found = [f for _, _, f in figures_in(text)]
    assert found == ["6.565 Hz", "213x", "645 tests", "45 deg", "6 dB", "2 mm", "3.5-14.1 Hz"]
    line4 = text.splitlines()[5]
    assert [bool(COMPARED.search(line4[:line4.index(f)])) for f in ("45 deg", "6 dB", "2 mm")] \
        == [True, True, True]


def test_agreement_is_at_the_quoted_precision():
    assert agrees(6.5649, "6.565") and agrees(6.5651, "6.565") and not agrees(6.566, "6.565")
    assert agrees(699.1, "699") and not agrees(700.0, "699")
    assert agrees(6.3e-7, "6.3e-7") and not agrees(6.4e-7, "6.3e-7")
    assert decimals("1e-6") == 6 and decimals("213") == 0
