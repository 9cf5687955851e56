"""Shell completion (documented in docs/getting-started.md): click's bash protocol completes commands
and options. Budget: < 5 s (two subprocesses)."""

from __future__ import annotations

import os
import subprocess
import sys


def _complete(words: str) -> list[str]:
    env = dict(os.environ, COMP_WORDS=words, COMP_CWORD=str(len(words.split(" ")) - 1),
               _FLTUNE_COMPLETE="bash_complete")
    r = subprocess.run([sys.executable, "-c", "from fltune.cli.main import main; main(prog_name='fltune')"],
                       env=env, capture_output=True, text=True, timeout=60)
    return [line.split(",", 1)[1] for line in r.stdout.splitlines() if "," in line]


def test_completes_command_names():
    assert _complete("fltune ve") == ["verify"]
    assert {"identify", "design", "verify", "export", "tune", "simulate"} <= set(_complete("fltune "))


def test_completes_options():
    assert "--monte-carlo" in _complete("fltune verify --mon")
