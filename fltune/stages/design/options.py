"""Design options: defaults and validation (one place; the CLI maps its flags onto these keys)."""

from __future__ import annotations

import math

from fltune.errors import InputError

__all__ = ["DEFAULT_OPTIONS", "MAX_FILTER_ORDER", "validate_options"]

DEFAULT_OPTIONS: dict = {
    "order": 2,                   # band-pass order (even; 2 = one biquad)
    "human_band_hz": None,        # None: robot requirements.human_band_hz, else 2.3 (paper III-B)
    "band_ratio": 2.0,            # preferred half-band ratio r: edges f_c/r, f_c r
    "certified": False,           # restrict K_s to the small-gain certified range
    "payload_points": 5,          # payloads over payload.mass_range (nominal always included)
    "n_modes": None,              # modes of the model basis used (None: all)
    "delay": None,                # torque delay in the design model: None = controller.delay_samples
                                  # of the recipe (default 1), True/False = one/no sample
    "damping_floor": None,        # minimum damping ratio of every closed-loop pole (None: half the
                                  # smallest open-loop, K_s = 0, pole damping ratio, at most 0.005)
    "gm_db": 6.0,                 # strain-loop gain margin
    "pm_deg": 45.0,               # strain-loop phase margin
    "vc_fraction": 0.5,           # peak |v_c| <= vc_fraction * V during the manoeuvre
    "manoeuvre_rad": 0.5,         # reference step (limited by V) for the v_c bound
    "keep_strain_gain": False,    # use the robot file's controller.strain_gain as given
    "joint_bandwidth_ratio": 5.0, # PID rule: joint bandwidth = lowest first mode / this
    "pid": None,                  # "keep" | "auto"; None: keep when the file gives gains, else auto
    "auto_bandwidth_ratio": 2.0,  # auto PID: sqrt(kp/J) <= lowest first mode / this
    "auto_overshoot_share": 0.5,  # auto PID: rigid overshoot <= this x velocity_tolerance (the flexible
                                  # modes add to it: paper recipe, verify 6.3 % vs rigid 4.2 %)
    "joint_pm_deg": 45.0,         # auto PID: joint-loop phase margin (with the delay)
    "joint_gm_db": 6.0,           # auto PID: joint-loop gain margin
    "sweep_points": 400,          # dense sweep verifying the optimiser
    "circle": True,               # circle criterion (KYP LMI)
}


#: Highest band-pass order accepted (4 biquads); higher orders only add phase lag at the mode.
MAX_FILTER_ORDER = 8


def validate_options(options: dict) -> dict:
    """Defaults overlaid with ``options``; InputError naming the option on a bad value."""
    unknown = set(options) - set(DEFAULT_OPTIONS)
    if unknown:
        raise InputError(f"unknown design option(s) {sorted(unknown)}; known: "
                         f"{sorted(DEFAULT_OPTIONS)}", field="options")
    opt = dict(DEFAULT_OPTIONS)
    opt.update({k: v for k, v in options.items() if v is not None})
    if int(opt["order"]) < 2 or int(opt["order"]) % 2 or int(opt["order"]) > MAX_FILTER_ORDER:
        raise InputError(f"must be an even band-pass order in 2..{MAX_FILTER_ORDER}, got "
                         f"{opt['order']}", field="--filter-order")
    if opt["pid"] not in (None, "keep", "auto"):
        raise InputError(f"must be keep or auto, got {opt['pid']!r}", field="--pid")
    if int(opt["payload_points"]) < 1:
        raise InputError(f"must be >= 1, got {opt['payload_points']}", field="--payload-points")
    # real-valued options: (key, CLI option, test, what is expected); NaN fails every test
    checks = (("band_ratio", "--band-ratio", lambda v: 1.0 < v < math.inf, "a finite ratio > 1"),
              ("human_band_hz", "--human-band-hz", lambda v: 0.0 < v < math.inf,
               "a positive finite frequency in Hz"),
              ("damping_floor", "--damping-floor", lambda v: 0.0 <= v < 1.0,
               "a damping ratio in [0, 1)"),
              ("vc_fraction", "--vc-fraction", lambda v: 0.0 < v <= 1.0, "a fraction in (0, 1]"),
              ("auto_overshoot_share", "auto_overshoot_share", lambda v: 0.0 < v <= 1.0,
               "a fraction in (0, 1]"),
              ("gm_db", "gm_db", lambda v: 0.0 <= v < math.inf, "a finite margin >= 0 dB"),
              ("pm_deg", "pm_deg", lambda v: 0.0 <= v < 180.0, "a margin in [0, 180) deg"),
              ("manoeuvre_rad", "manoeuvre_rad", lambda v: 0.0 < v < math.inf,
               "a positive finite angle in rad"))
    for key, name, ok, what in checks:
        v = opt[key]
        if v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not ok(float(v)):
            raise InputError(f"must be {what}, got {v!r}", field=name)
    return opt


