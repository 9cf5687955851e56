"""verify's joint-range check (issue 12): ``<scenario>.fl-vb-psmc.joint_range_exceeded_rad <= 0``.

The metric against hand-made angle series, and the check on the paper recipe: free motion stays in
range (passes, value exactly 0); the large human push drives the arm into the upper end stop
(fails: the stop's penetration is the value)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import fltune
from fltune.stages.verify.evaluate import joint_range_exceeded

RECIPE = Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml"


def test_metric_is_the_excursion_beyond_the_range():
    rng = (-1.0, 0.5)
    assert joint_range_exceeded(np.array([-0.99, 0.0, 0.5]), rng) == 0.0
    assert joint_range_exceeded(np.array([-1.2, 0.0, 0.51]), rng) == pytest.approx(0.2)
    assert joint_range_exceeded(np.array([-0.5, 0.8, math.nan]), rng) == pytest.approx(0.3)


@pytest.fixture(scope="module")
def result():
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.stages.verify import run_verify
    params = design_parameters(build_model(load_robot(RECIPE)), payload_points=2, circle=False)
    return run_verify(params, scenarios=["free_motion", "human_push"], linear=False, time_scale=0.3)


def test_check_passes_in_range_and_fails_into_the_stop(result):
    checks = {c.name: c for c in result.checks}
    fm = checks["free_motion.fl-vb-psmc.joint_range_exceeded_rad"]
    assert fm.passed and fm.value == 0.0 and fm.limit == 0.0
    hp = checks["human_push.fl-vb-psmc.joint_range_exceeded_rad"]
    th = result.series[("human_push", "fl-vb-psmc")]["theta"] if ("human_push", "fl-vb-psmc") in result.series \
        else None
    assert hp.value > 0 and not hp.passed
    # the stop holds: penetration of a 1e4 N m/rad stop, far below the 4.7 deg the arm overran the
    # range by before the stops existed
    assert hp.value < math.radians(1.0)
    if th is not None:
        assert hp.value == pytest.approx(max(0.0, np.max(th) - math.pi / 2, -math.pi / 2 - np.min(th)))
