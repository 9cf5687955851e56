"""Wrong but well-formed parameter sets for the verify sabotage tests, and a cached ``fltune verify`` runner.

Each sabotage takes the PARAMS dict that ``fltune design`` wrote for the paper recipe and changes one
thing a person could get wrong on a bench, keeping the file internally consistent (a moved band-pass
gets its SOS recomputed by :func:`fltune.filters.bandpass_from_edges`, so ``filter.sos`` and the band
edges agree). The runs go through the CLI (``fltune verify --json``) and are cached per process, so
the test modules that share this file design and verify each set once.

The requirements of a configuration are the test bench, fixed before any run: they are chosen so
that the unsabotaged design passes the check a sabotage must fail, on the short horizons
(``--time-scale 0.3``) the tests use.
"""

from __future__ import annotations

import copy
import functools
import json
import math
import tempfile
from pathlib import Path

import fltune

RECIPE = Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml"
TS = "0.3"

#: the bench of the full run (every scenario, corners): loose enough for the good set on short horizons
R_FULL = {"tip_error_m": 0.003, "robust_tip_error_m": 0.010, "velocity_tolerance": 0.35,
          "residual_vibration_strain": 2e-3, "recovery_overshoot_rad": 0.08, "min_damping_ratio": 0.002,
          # the large push presses the paper arm ~8 mrad into its end stop at this time scale
          "joint_range_exceeded_rad": 0.02}
#: collision only, the nominal recovery and a contact-force limit far above any impact
R_COLLISION = {"recovery_overshoot_rad": 0.05, "max_contact_force_n": 1e4}
#: a contact-force limit below the statics floor F_c / L of the shared torque limit: any contact fails it
R_CONTACT_FLOOR = {"max_contact_force_n": 0.5 * 2.0 / 0.5}

CONFIGS = {
    "full": ([], R_FULL),
    "collision": (["collision"], R_COLLISION),
    "contact_floor": (["collision"], R_CONTACT_FLOOR),
    # the push recovery at the light-joint corner (joint.rotor_inertia x 0.7, issue 12's uncertainty)
    # exceeds V (1 + 0.35): a wider speed tolerance for the set that must pass that one check
    "full_push_speed": ([], {**R_FULL, "velocity_tolerance": 0.6}),
}


@functools.lru_cache(maxsize=None)
def base_params() -> dict:
    """The paper recipe's design (two payload points, no circle criterion: the fast options)."""
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    return design_parameters(build_model(load_robot(RECIPE)), payload_points=2, circle=False)


def _copy(p: dict) -> dict:
    return copy.deepcopy(p)


def deflection_zeroed(p: dict) -> dict:
    """Deflection compensation zeroed: first-order coefficient and every table offset 0."""
    q = _copy(p)
    d = q["deflection"]
    d["coefficient_rad"] = 0.0
    d["table"]["offset_rad"] = [0.0] * len(d["table"]["offset_rad"])
    sch = d.get("payload_schedule")     # the schedule too: verify tells the runtime each payload
    if sch:
        sch["offset_rad"] = [[0.0] * len(r) for r in sch["offset_rad"]]
        sch["coefficient_rad"] = [0.0] * len(sch.get("coefficient_rad", []))
    return q


def ks_flipped(p: dict) -> dict:
    """Strain-feedback gain K_s with the sign flipped (removes damping instead of adding it)."""
    q = _copy(p)
    q["strain_feedback"]["gain"] = -float(q["strain_feedback"]["gain"])
    return q


def v_tripled(p: dict) -> dict:
    """Velocity bound V tripled."""
    q = _copy(p)
    q["vbpsmc"]["velocity_limit"] = 3.0 * float(q["vbpsmc"]["velocity_limit"])
    return q


def h_x10(p: dict) -> dict:
    """Proxy time constant H x 10."""
    q = _copy(p)
    q["vbpsmc"]["time_constant"] = 10.0 * float(q["vbpsmc"]["time_constant"])
    return q


def band_3x(p: dict) -> dict:
    """Band-pass centred at 3x the first clamped mode, same edge ratio, SOS recomputed."""
    from fltune.filters import bandpass_from_edges
    q = _copy(p)
    f = q["filter"]
    f1 = float(q["model"]["modes"][0]["frequency_hz"])
    r = math.sqrt(float(f["high_hz"]) / float(f["low_hz"]))
    bp = bandpass_from_edges(3.0 * f1 / r, 3.0 * f1 * r, float(q["sample_rate_hz"]), int(f["order"]))
    q["filter"] = {**f, **bp.to_dict()}
    return q


def kd_halved(p: dict) -> dict:
    """PID derivative gain halved."""
    q = _copy(p)
    q["vbpsmc"]["kd"] = 0.5 * float(q["vbpsmc"]["kd"])
    return q


def torque_below_gravity(p: dict) -> dict:
    """Torque limit F set to half the rigid gravity torque of the arm."""
    q = _copy(p)
    q["vbpsmc"]["torque_limit"] = 0.5 * float(q["model"]["rigid"]["gravity_torque_nm"])
    return q


SABOTAGE = {"none": _copy, "deflection_zeroed": deflection_zeroed, "ks_flipped": ks_flipped,
            "v_tripled": v_tripled, "h_x10": h_x10, "band_3x": band_3x, "kd_halved": kd_halved,
            "torque_below_gravity": torque_below_gravity}

_TMP = None


def params_file(name: str) -> Path:
    """The sabotaged set written as a PARAMS.yaml (what a user would hand to ``fltune verify``)."""
    global _TMP
    from fltune.fileio import atomic_write_text, dump_yaml
    if _TMP is None:
        _TMP = Path(tempfile.mkdtemp(prefix="fltune-sabotage-"))
    path = _TMP / f"{name}.yaml"
    if not path.exists():
        atomic_write_text(path, dump_yaml(SABOTAGE[name](base_params())))
    return path


@functools.lru_cache(maxsize=None)
def verify(name: str, config: str) -> tuple[int, dict]:
    """``fltune verify SET --json --time-scale 0.3 [--scenario ...] --require ...``: (exit code, JSON)."""
    from click.testing import CliRunner
    from fltune.cli.main import main
    scen, req = CONFIGS[config]
    args = ["verify", str(params_file(name)), "--json", "--time-scale", TS, "--monte-carlo", "0"]
    for s in scen:
        args += ["--scenario", s]
    for k, v in req.items():
        args += ["--require", f"{k}={v!r}"]
    r = CliRunner().invoke(main, args, catch_exceptions=False)
    assert r.exit_code in (0, 1), r.output
    return r.exit_code, json.loads(r.stdout)


def checks_by_name(d: dict) -> dict[str, dict]:
    return {c["name"]: c for c in d["checks"]}
