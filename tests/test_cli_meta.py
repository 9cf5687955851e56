"""Meta-tests of the command line: start-up stays light, every command has help and a docs page."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

from fltune.cli.main import COMMANDS, main

REPO = Path(__file__).resolve().parents[1]
HEAVY = ("casadi", "cvxpy", "matplotlib", "control", "scipy")


def _modules_loaded_by(args: list[str]) -> set[str]:
    code = (
        "import sys\n"
        "from fltune.cli.main import main\n"
        f"try:\n    main({args!r}, standalone_mode=False)\n"
        "except SystemExit:\n    pass\n"
        "sys.stderr.write('\\n'.join(sorted(sys.modules)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(out.stderr.split())


def test_help_and_version_import_no_heavy_library():
    for args in (["--help"], ["--version"]):
        loaded = _modules_loaded_by(args)
        heavy = sorted(m for m in loaded if m.split(".")[0] in HEAVY)
        assert not heavy, f"fltune {' '.join(args)} imported {heavy}"


def test_version_matches_package():
    import fltune

    res = CliRunner().invoke(main, ["--version"])
    assert res.exit_code == 0
    assert fltune.__version__ in res.output


def test_every_command_has_help_and_docs_page():
    runner = CliRunner()
    docs = "\n".join(p.read_text(encoding="utf-8") for p in (REPO / "docs").glob("*.md"))
    listing = runner.invoke(main, ["--help"]).output
    for name in COMMANDS:
        res = runner.invoke(main, [name, "--help"])
        assert res.exit_code == 0, f"fltune {name} --help failed: {res.output}"
        assert len(res.output.strip().splitlines()) > 3, f"fltune {name} has no real help text"
        assert name in listing
        assert f"fltune {name}" in docs, f"no docs page mentions `fltune {name}`"


def _command(name):
    import importlib
    return importlib.import_module(COMMANDS[name][0]).command


def test_every_command_follows_the_cli_conventions():
    """docs/contracts.md, "CLI conventions": --json, -o or --out-dir, -q and -v on every command."""
    for name in COMMANDS:
        opts = {o for p in _command(name).params for o in getattr(p, "opts", [])}
        assert "--json" in opts, f"fltune {name} has no --json"
        assert "-o" in opts or "--out-dir" in opts, f"fltune {name} has neither -o nor --out-dir"
        assert {"-q", "--quiet", "-v", "--verbose"} <= opts, f"fltune {name} lacks -q/-v"
        if "--out-dir" in opts:
            assert "-o" not in opts or name == "verify"


def test_every_option_is_documented():
    """Every option of every command appears in docs/*.md (as a whole word: --out is not --out-dir)."""
    import re
    docs = "\n".join(p.read_text(encoding="utf-8") for p in (REPO / "docs").glob("*.md"))
    missing = []
    for name in COMMANDS:
        for p in _command(name).params:
            for o in getattr(p, "opts", []) + getattr(p, "secondary_opts", []):
                if o.startswith("-") and not re.search(re.escape(o) + r"(?![\w-])", docs):
                    missing.append(f"fltune {name} {o}")
    assert not missing, f"options not documented under docs/: {missing}"
