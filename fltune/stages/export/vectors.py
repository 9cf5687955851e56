"""Closed-loop test vectors for a controller runtime: every input to and output of each controller step,
from the Python reference controllers (:mod:`fltune.control`), at full precision.

How a vector set is made:

1. closed loop: the reference controller drives a plant for ``duration_s`` at the designed rate, with a
   reference that exercises every branch (ramps faster than the velocity bound V, steps that saturate the
   torque limit F, slow sweeps through the deflection table) and a push that holds the link off its
   reference. The plant is the fltune simulator (``plant="sim"``: :func:`fltune.sim.simulate` on the
   model embedded in PARAMS, reference loop) or a small rigid joint with one strain mode
   (``plant="rigid"``, :func:`rigid_plant_run`, used when the simulator or the model is unavailable and
   by the fast tests);
2. the recorded controller inputs (what the controller saw: quantised encoder angle, measured strain)
   get fault samples injected (NaN strain, infinite reference, NaN angle, a burst of each);
3. the input sequence is replayed through a fresh reference controller and every output is recorded.
   Step 3 makes the file exactly "this input sequence gives these outputs", faults included.

CSV: ``#`` comment lines (provenance, plant, reset angle, columns and units), one header line, then one
row per sample; floats as ``repr`` (shortest round trip), ``nan``/``inf`` for non-finite values, booleans
as 0/1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fltune.fileio import format_float

__all__ = ["INPUT_COLUMNS", "OUTPUT_COLUMNS", "COLUMNS", "VectorSet", "make_test_vectors",
           "rigid_plant_run", "replay", "default_reference", "render_csv", "read_csv",
           "DEFAULT_FAULTS"]

INPUT_COLUMNS = ("t_s", "theta_d_rad", "theta_rad", "strain")
#: output column -> key of ``controller.signals`` (``None``: the step's return value)
_SIGNAL_OF = {
    "torque_nm": None,
    "proxy_angle_rad": "proxy_angle",
    "proxy_velocity_rad_s": "proxy_velocity",
    "sliding_velocity_rad_s": "sliding_velocity",
    "coupling_error_rad": "coupling_error",
    "integral_rad_s": "integral",
    "v_c_rad_s": "v_c",
    "theta_d_compensated_rad": "theta_d_compensated",
    "torque_star_nm": "torque_star",
    "torque_vb_nm": "torque_vb",
    "torque_gc_nm": "torque_gc",
    "torque_unclamped_nm": "torque_unclamped",
    "saturated": "saturated",
    "actuator_saturated": "actuator_saturated",
    "fault": "fault",
    "fault_now": "fault_now",
}
OUTPUT_COLUMNS = tuple(_SIGNAL_OF)
COLUMNS = INPUT_COLUMNS + OUTPUT_COLUMNS
_INT_COLUMNS = ("saturated", "actuator_saturated", "fault", "fault_now")

#: (time s, input column, value): samples replaced after the closed-loop run (step 2 above)
DEFAULT_FAULTS = ((5.0, "strain", math.nan), (5.5, "theta_d_rad", math.inf),
                  (6.0, "theta_rad", math.nan), (6.2, "theta_rad", -math.inf),
                  (6.4, "strain", math.inf), (6.4, "theta_d_rad", math.nan))


@dataclass
class VectorSet:
    """A test-vector set: columns (numpy arrays), the reset angle and provenance lines."""
    columns: dict[str, np.ndarray]
    reset_theta_rad: float
    controller: str
    plant: str
    header: list[str] = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.columns["t_s"])


def default_reference(t: float) -> float:
    """Reference exercising every branch, rad: ramps faster than typical V, steps, slow sweeps.

    Period 20 s: 0-2 s hold 0; 2-4 s ramp to 1.2 rad at 0.6 rad/s; 4-8 s step to -0.4 rad (saturates);
    8-14 s sinusoid 0.8 sin(2 pi 0.3 t) (deflection table sweep); 14-20 s hold 0.3 rad.
    """
    tc = math.fmod(t, 20.0)
    if tc < 2.0:
        return 0.0
    if tc < 4.0:
        return 0.6 * (tc - 2.0)
    if tc < 8.0:
        return -0.4
    if tc < 14.0:
        return 0.8 * math.sin(2.0 * math.pi * 0.3 * (tc - 8.0))
    return 0.3


class _Recorder:
    """Wraps a controller and records what it saw (inputs) during a closed-loop run."""

    def __init__(self, inner):
        self.inner = inner
        self.name = inner.name
        self.params = inner.params
        self.inputs: list[tuple[float, float, float]] = []
        self.reset_theta = 0.0

    @property
    def signals(self):
        return self.inner.signals

    def reset(self, theta):
        self.reset_theta = float(theta)
        self.inner.reset(theta)

    def step(self, theta_d, theta, strain):
        self.inputs.append((float(theta_d), float(theta), float(strain)))
        return self.inner.step(theta_d, theta, strain)

    def state(self):
        return self.inner.state()


def rigid_plant_run(controller, duration_s: float, *, inertia_kg_m2: float = 0.05,
                    gravity_torque_nm: float = 1.0, viscous_nm_s_rad: float = 0.02,
                    mode_hz: float = 5.0, mode_damping: float = 0.01, strain_per_rad_s2: float = -2e-5,
                    encoder_rad: float = 2 * math.pi / 40000, push_nm: float = 1.5,
                    push_window_s: tuple[float, float] = (15.0, 16.5), reference=default_reference,
                    substeps: int = 4) -> tuple[float, list[tuple[float, float, float]]]:
    """Closed loop of ``controller`` with a rigid joint plus one strain mode, the inputs it saw.

    Plant (semi-implicit Euler, ``substeps`` per sample, torque held over the period):
    ``J theta'' = tau - b theta' - c_g cos(theta) + tau_push``; the strain mode
    ``q'' + 2 zeta w q' + w^2 q = theta''`` (an acceleration-driven vibration, eq. 12's dynamic part) gives
    ``strain = strain_per_rad_s2 * w^2 * q`` plus the static gravity strain ``-1e-4 cos(theta)``.
    Encoder quantised to ``encoder_rad``. A rehearsal plant for test vectors, not a model of a robot.

    Returns
    -------
    reset_theta : float
    inputs : list of (theta_d, theta_measured, strain) per sample
    """
    fs = controller.params.sample_rate_hz
    T = 1.0 / fs
    n = int(round(duration_s * fs))
    h = T / substeps
    w0 = 2 * math.pi * mode_hz
    theta, omega, q, qd = 0.0, 0.0, 0.0, 0.0
    rec = _Recorder(controller)
    rec.reset(0.0)
    for k in range(n):
        t = k * T
        theta_m = encoder_rad * math.floor(theta / encoder_rad + 0.5)
        strain = strain_per_rad_s2 * w0 * w0 * q - 1e-4 * math.cos(theta)
        tau = rec.step(reference(t), theta_m, strain)
        push = push_nm if push_window_s[0] <= math.fmod(t, 20.0) < push_window_s[1] else 0.0
        for _ in range(substeps):
            acc = (tau - viscous_nm_s_rad * omega - gravity_torque_nm * math.cos(theta) + push) / inertia_kg_m2
            qdd = acc - 2 * mode_damping * w0 * qd - w0 * w0 * q
            omega += h * acc
            theta += h * omega
            qd += h * qdd
            q += h * qd
    return rec.reset_theta, rec.inputs


def _sim_run(model, controller, duration_s: float, reference=default_reference):
    """Closed loop with the fltune simulator (reference loop), returns (reset_theta, inputs)."""
    from fltune.sim import Push, Scenario, simulate
    L = model.robot.link.length_m
    scen = Scenario(duration_s=duration_s, reference=reference,
                    pushes=(Push(position_m=0.8 * L, t_on_s=15.0, t_off_s=16.5, force_n=2.0),),
                    name="export-test-vectors")
    rec = _Recorder(controller)
    simulate(model, rec, scen, method="reference")
    return rec.reset_theta, rec.inputs


def replay(controller, reset_theta: float, inputs, sample_rate_hz: float) -> dict[str, np.ndarray]:
    """Step ``controller`` through ``inputs`` after ``reset(reset_theta)``; every column as an array."""
    controller.reset(reset_theta)
    T = 1.0 / sample_rate_hz
    cols: dict[str, list] = {c: [] for c in COLUMNS}
    for k, (thd, th, eps) in enumerate(inputs):
        tau = controller.step(thd, th, eps)
        sig = controller.signals
        cols["t_s"].append(k * T)
        cols["theta_d_rad"].append(thd)
        cols["theta_rad"].append(th)
        cols["strain"].append(eps)
        for col, key in _SIGNAL_OF.items():
            v = tau if key is None else sig.get(key, math.nan)
            cols[col].append(int(v) if col in _INT_COLUMNS else float(v))
    return {c: np.asarray(v, dtype=np.int64 if c in _INT_COLUMNS else float) for c, v in cols.items()}


class _RawSignal:
    """Replay wrapper: the strain column holds the raw reading (``strain_gauge.signal`` unit); the
    controller is told ``payload_kg`` after every reset (``set_payload``) when one is given."""

    def __init__(self, inner, payload_kg=None):
        self.inner = inner
        self.payload_kg = payload_kg

    @property
    def signals(self):
        return self.inner.signals

    def reset(self, theta):
        self.inner.reset(theta)
        if self.payload_kg is not None:
            self.inner.set_payload(self.payload_kg)

    def step(self, theta_d, theta, raw):
        p = self.inner.params
        if hasattr(self.inner, "step_signal"):
            return self.inner.step_signal(theta_d, theta, raw)
        return self.inner.step(theta_d, theta, p.strain_signal_sign * (float(raw) - p.strain_signal_offset)
                               / p.strain_signal_per_strain)


def make_test_vectors(params: dict[str, Any], *, controller: str = "fl-vb-psmc", duration_s: float = 60.0,
                      plant: str = "auto", faults=DEFAULT_FAULTS, source: str = "<params>",
                      payload_kg: float | None = None) -> VectorSet:
    """Test vectors of one controller variant of a design parameter set.

    Parameters
    ----------
    params : dict
        Design parameter set (schema ``fltune-params/1``).
    controller : str
        Variant name (``fltune.control.CONTROLLER_NAMES``).
    duration_s : float
        Closed-loop duration, s (60 s at 1 kHz = 60000 rows).
    plant : {"auto", "sim", "rigid"}
        "sim": fltune.sim on ``params["model"]``; "rigid": :func:`rigid_plant_run`; "auto": sim when the
        simulator and the embedded model load, rigid otherwise (the CSV header says which was used).
    faults : sequence of (t_s, column, value)
        Input samples replaced before the replay (default :data:`DEFAULT_FAULTS`, those within the run).
    payload_kg : float, optional
        Payload told to the controller after the reset (``set_payload``; the CSV header carries
        ``# payload_kg=``, the C driver calls ``fltune_set_payload``). None: the nominal map.

    The ``strain`` column is the raw reading in the parameter set's signal unit
    (``strain_feedback.signal_unit``; m/m by default): ``sign * signal_per_strain * eps + offset``.
    """
    from fltune import __version__
    from fltune.control import make_controller
    from fltune.errors import InputError
    from fltune.fileio import canonical_hash
    from fltune.params import ControllerParams

    if plant not in ("auto", "sim", "rigid"):
        raise InputError(f"must be 'auto', 'sim' or 'rigid', got {plant!r}", field="plant")
    if not duration_s > 0:
        raise InputError(f"must be > 0 s, got {duration_s!r}", field="duration_s")
    cp = ControllerParams.from_design_dict(params, source=source)
    fs = cp.sample_rate_hz
    used = None
    note = ""
    if plant in ("auto", "sim"):
        try:
            from fltune.model import Model
            model = Model.from_dict(params["model"], source=source)
            reset_theta, inputs = _sim_run(model, make_controller(controller, cp), duration_s)
            used = "fltune.sim.simulate(method='reference') on the model embedded in PARAMS"
        except Exception as exc:  # noqa: BLE001 - fall back to the rigid plant, say why
            if plant == "sim":
                raise
            note = f"simulator unavailable ({type(exc).__name__}: {str(exc)[:120]})"
    if used is None:
        m = params.get("model") or {}
        rigid = m.get("rigid", {}) if isinstance(m, dict) else {}
        J = float(rigid.get("inertia_kg_m2", 0.05) or 0.05)
        cg = float(rigid.get("gravity_torque_nm", cp.gravity_compensation_nm))
        modes = m.get("modes") if isinstance(m, dict) else None
        f1 = float(modes[0]["frequency_hz"]) if modes else (float(params.get("filter", {}).get(
            "center_hz", 5.0)) or 5.0)
        reset_theta, inputs = rigid_plant_run(make_controller(controller, cp), duration_s,
                                              inertia_kg_m2=J, gravity_torque_nm=cg, mode_hz=f1)
        used = (f"rigid joint + one strain mode (fltune.stages.export.vectors.rigid_plant_run, J = {J!r} kg m^2, "
                f"c_g = {cg!r} N m, mode {f1!r} Hz)")
    inputs = [list(r) for r in inputs]
    injected = []
    idx = {"theta_d_rad": 0, "theta_rad": 1, "strain": 2}
    for t, col, val in faults or ():
        k = int(round(t * fs))
        if 0 <= k < len(inputs):
            inputs[k][idx[col]] = float(val)
            injected.append(f"{col}={val!r} at sample {k}")
    raw = (cp.strain_signal_per_strain, cp.strain_signal_offset, cp.strain_signal_sign) != (1.0, 0.0, 1.0)
    if raw:
        for r in inputs:
            r[2] = cp.strain_signal_sign * cp.strain_signal_per_strain * r[2] + cp.strain_signal_offset
    ctrl = make_controller(controller, cp)
    if raw or payload_kg is not None:
        ctrl = _RawSignal(ctrl, payload_kg)
    cols = replay(ctrl, reset_theta, inputs, fs)
    unit = str((params.get("strain_feedback") or {}).get("signal_unit", "strain"))
    header = [
        f"fltune test vectors, fltune {__version__}, controller {controller}",
        f"design file hash {canonical_hash(params)}, sample rate {fs!r} Hz, {len(inputs)} samples",
        f"plant: {used}" + (f"; {note}" if note else ""),
        "inputs recorded in closed loop, then replayed through fltune.control."
        f"make_controller({controller!r}, ...) after reset(reset_theta_rad); outputs from the replay",
        "injected faults: " + (", ".join(injected) if injected else "none"),
        f"units: angles rad, strain {'m/m' if not raw else 'raw reading in ' + unit}, torques N m, "
        "velocities rad/s, integral rad s; fault = latched "
        "bits (1 THETA, 2 STRAIN, 4 REFERENCE, 8 NUMERIC), fault_now = this sample",
    ]
    if payload_kg is not None:
        header.append(f"payload_kg={format_float(float(payload_kg))}")
    return VectorSet(columns=cols, reset_theta_rad=float(reset_theta), controller=controller,
                     plant=used, header=header)


def _fmt(v) -> str:
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return format_float(float(v))


def render_csv(vs: VectorSet) -> str:
    """CSV text of a vector set (deterministic)."""
    lines = [f"# {h}" for h in vs.header]
    lines.append(f"# reset_theta_rad={_fmt(vs.reset_theta_rad)}")
    lines.append(",".join(COLUMNS))
    cols = [vs.columns[c] for c in COLUMNS]
    ints = [c in _INT_COLUMNS for c in COLUMNS]
    for k in range(vs.n):
        lines.append(",".join(str(int(col[k])) if isint else _fmt(col[k])
                              for col, isint in zip(cols, ints)))
    return "\n".join(lines) + "\n"


def read_csv(path) -> tuple[dict[str, np.ndarray], float]:
    """Read a vector CSV (this module's or the C driver's): columns and the reset angle."""
    reset = 0.0
    header = None
    rows = []
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            if line.startswith("#"):
                if "reset_theta_rad=" in line:
                    reset = float(line.split("reset_theta_rad=", 1)[1])
                continue
            if header is None:
                header = line.split(",")
                continue
            rows.append([float(x) for x in line.split(",")])
    arr = np.asarray(rows, dtype=float).reshape(-1, len(header or ()))
    return {h: arr[:, i] for i, h in enumerate(header or ())}, reset
