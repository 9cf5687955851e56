"""Shared test configuration: headless matplotlib, a deterministic hypothesis profile, paths."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# Small dense matrices everywhere: threaded BLAS only adds contention on a 2-core machine
# (measured: a 201x201 eigh 1.35 s threaded under load vs 8 ms single-threaded).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

try:
    from hypothesis import HealthCheck, settings

    settings.register_profile(
        "fltune",
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    settings.load_profile("fltune")
except ImportError:  # pragma: no cover
    pass

REPO = Path(__file__).resolve().parents[1]
RECIPES = REPO / "recipes"


@pytest.fixture
def repo_root() -> Path:
    return REPO


@pytest.fixture
def recipes_dir() -> Path:
    return RECIPES


@pytest.fixture
def paper_recipe() -> Path:
    return RECIPES / "paper-al-beam.yaml"
