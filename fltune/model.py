"""The modal model: what ``fltune identify`` computes and writes, what design and sim read.

Mode shapes are those of the link clamped at the hub (rotating frame) with the payload mass and
rotary inertia at the tip, mass-normalised with the tip-inclusive inner product
``int rhoA phi_i phi_j dx + M phi_i(L) phi_j(L) + J phi_i'(L) phi_j'(L) = delta_ij``, sign fixed by
``phi(L) > 0``. Then the modal stiffness is ``omega_j**2`` and the joint-acceleration coupling is
``participation_j = int rhoA x phi_j dx + M L phi_j(L) + J phi_j'(L)`` (the k_dyn of eq. 12 up to the
strain gain). Modal coordinates eta_j have units sqrt(kg) m.

The modal equations these data define (rotating frame, joint angle theta):

    eta_j'' + 2 zeta_j omega_j eta_j' + omega_j^2 eta_j = -participation_j theta''
                                                         - g cos(theta) gravity_load_factor_j
    strain(x_s) = sum_j strain_per_modal_coordinate_j eta_j

so eq. 12's gains are ``k_dyn,j = -participation_j * strain_j`` (strain per rad) and, for gravity,
``-g cos(theta) * gravity_load_factor_j * strain_j``. Pinned-hub (free-joint) modes are normalised
with the extra hub term ``J_h phi'(0)^2`` (``J_h = hub_inertia + rotor_inertia N^2``).

``Model.from_dict`` RELOADS the stored numbers (it does not recompute them), so a model calibrated
from measurements (``source: measured`` modes) survives a round trip; it re-validates the embedded
robot with :func:`fltune.robot.robot_from_dict` and checks ``input_hash`` against it (an edited robot
section is an error: re-run ``fltune identify``). See docs/theory-modal-model.md.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fltune.fileio import nonfinite_from_text

__all__ = ["Mode", "RigidBody", "GravityDeflection", "Model", "build_model", "rebuild_model", "load_model",
           "MODEL_SCHEMA", "input_hash_of", "CURVATURE_NODE_RATIO", "FE_ELEMENTS",
           "SHAPE_SAMPLES"]

MODEL_SCHEMA = "fltune-model/1"
#: A gauge is "near a curvature node" of mode j when |phi_j''(x_s)| < this * max_x |phi_j''(x)|.
CURVATURE_NODE_RATIO = 0.10
#: Hermite-cubic elements of the cross-check (mode 1 to ~1e-8, mode 10 to ~2e-6; 200 costs 4x).
FE_ELEMENTS = 120
#: Points of the sampled shape written to the model file (x = 0 .. L).
SHAPE_SAMPLES = 21
#: FE relative difference above which a warning is issued.
FE_WARN = 1e-4
#: Static tip deflection / L above which a warning is issued, and above which build_model refuses.
LARGE_DEFLECTION_WARN = 0.05
LARGE_DEFLECTION_ERROR = 0.5


@dataclass(frozen=True)
class Mode:
    """One mode (0-based ``index``): clamped-payload (the basis) or pinned-hub."""
    index: int
    lam: float                    # lambda = beta * L (dimensionless)
    beta_per_m: float             # beta = lam / L
    omega_rad_s: float
    frequency_hz: float
    damping_ratio: float
    coefficients: tuple[float, float, float, float]  # phi = C1 cos bx + C2 sin bx + C3 cosh bx + C4 sinh bx (mass-normalised)
    modal_mass_kg: float          # modal mass of the shape scaled to phi(L) = 1
    participation: float          # int rhoA x phi + M L phi(L) + J phi'(L), sqrt(kg) m
    gravity_load_factor: float    # k_stat: int rhoA phi + M phi(L), sqrt(kg)
    strain_per_modal_coordinate: float   # (h/2) phi''(x_s), 1/(sqrt(kg) m)
    tip_displacement_per_modal_coordinate: float  # phi(L)
    tip_slope_per_modal_coordinate: float         # phi'(L)
    fe_relative_difference: float  # |f_exact - f_FE| / f_exact
    pinned_hub_frequency_hz: float | None = None  # same mode with the hub free (inertia J_hub + J_m N^2)
    # --- added fields (defaults keep the contract) ---
    source: str = "geometry"                      # "geometry" | "measured"
    geometry_frequency_hz: float | None = None    # the geometric value when measured data replace it
    measured: dict | None = None                  # frequency, damping, CIs (E7)
    boundary: str = "clamped"                     # which boundary set the mode belongs to
    length_m: float | None = None                 # L (for the stable basis)
    stable_coefficients: tuple[float, float, float, float] | None = None
    # phi = a cos bx + b sin bx + c exp(-bx) + d exp(-b(L - x)): no cancellation at high modes
    k_dyn: float = float("nan")                   # eq. 12: -participation * strain, strain/rad
    k_stat_strain: float = float("nan")           # eq. 12 at theta=0: -g k_stat * strain, 1/s^2
    gauge_curvature_ratio: float = float("nan")   # |phi''(x_s)| / max |phi''| on the link
    fe_frequency_hz: float | None = None          # the FE cross-check frequency

    def _eval(self, x, k: int) -> np.ndarray:
        if self.stable_coefficients is not None and self.length_m is not None:
            from fltune.modal import eval_stable
            return eval_stable(self.stable_coefficients, self.beta_per_m, self.length_m, x, k)
        b = self.beta_per_m
        x = np.asarray(x, dtype=float)
        c1, c2, c3, c4 = self.coefficients
        ph = k * math.pi / 2.0
        # cosh/sinh derivatives alternate
        ch, sh = (np.cosh(b * x), np.sinh(b * x)) if k % 2 == 0 else (np.sinh(b * x), np.cosh(b * x))
        return b ** k * (c1 * np.cos(b * x + ph) + c2 * np.sin(b * x + ph) + c3 * ch + c4 * sh)

    def shape(self, x) -> np.ndarray:
        """phi(x), mass-normalised, x in m (array or scalar)."""
        return self._eval(x, 0)

    def slope(self, x) -> np.ndarray:
        """phi'(x), 1/m units of shape."""
        return self._eval(x, 1)

    def curvature(self, x) -> np.ndarray:
        """phi''(x)."""
        return self._eval(x, 2)

    def derivative(self, x, k: int = 0) -> np.ndarray:
        """k-th x-derivative of phi."""
        return self._eval(x, k)


@dataclass(frozen=True)
class RigidBody:
    inertia_kg_m2: float          # J_hub + J_m N^2 + rhoA L^3/3 + M L^2 + J_payload, about the joint
    gravity_torque_nm: float      # c in tau_gc = c cos(theta): (m_link L/2 + M L) g
    link_inertia_kg_m2: float
    reflected_rotor_inertia_kg_m2: float
    hub_inertia_kg_m2: float = 0.0
    payload_inertia_kg_m2: float = 0.0   # M L^2 + J about the joint
    mass_kg: float = 0.0                 # link + payload


@dataclass(frozen=True)
class GravityDeflection:
    """Quasi-static gravity deflection (eqs. 13-15), at theta = 0 unless stated."""
    tip_deflection_m: float       # signed, negative towards gravity
    tip_slope_rad: float          # signed
    static_strain_at_gauge: float # signed (see robot.py strain convention)
    joint_offset_rad: float       # exact theta_e at theta_d = 0 (tip polar angle = theta_d)
    coefficient_rad: float        # c in the first-order form theta_e ~ c cos(theta_d)
    first_order_max_error_rad: float  # max |exact - first-order| over the table range
    table_theta_rad: tuple[float, ...]
    table_offset_rad: tuple[float, ...]
    # --- added fields ---
    length_m: float = float("nan")
    modal_tip_deflection_m: float = float("nan")   # the same through the n clamped modes
    modal_coordinates: tuple[float, ...] = ()       # static eta_j at theta = 0, sqrt(kg) m
    tip_error_without_compensation_m: float = float("nan")  # L * |atan(w_L(0)/L)| at theta = 0

    def tip_deflection(self, theta) -> np.ndarray:
        """Signed static tip deflection at joint angle theta, m (``w_L(0) cos theta``)."""
        return self.tip_deflection_m * np.cos(theta)

    def static_strain(self, theta) -> np.ndarray:
        """Static gauge strain at joint angle theta (``eps(0) cos theta``)."""
        return self.static_strain_at_gauge * np.cos(theta)

    def joint_offset(self, theta_d) -> np.ndarray:
        """Exact offset theta_e(theta_d), rad (Newton; see :func:`fltune.statics.joint_offset`)."""
        from fltune.statics import joint_offset
        return joint_offset(theta_d, self.tip_deflection_m, self.length_m)


@dataclass(frozen=True)
class Model:
    robot: Any                    # fltune.robot.Robot
    modes: tuple[Mode, ...]
    rigid: RigidBody
    gravity: GravityDeflection
    boundary: str                 # robot.boundary: "clamped" | "pinned-hub" (which set ``modes`` holds)
    clamped_modes: tuple[Mode, ...] = ()  # always the clamped-payload set: the assumed-mode basis
                                          # (eq. 2) used by design and sim; == modes when clamped
    hub_modes: tuple[Mode, ...] = ()      # pinned-hub (free joint) modes, always computed
    fltune_version: str = ""
    input_hash: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def basis(self) -> tuple[Mode, ...]:
        """The clamped-payload assumed-mode basis (what design and sim use)."""
        return self.clamped_modes or self.modes

    @property
    def n_modes(self) -> int:
        return len(self.modes)

    @property
    def warnings(self) -> list[str]:
        return list(self.extra.get("warnings", []))

    def to_dict(self) -> dict[str, Any]:
        """The model file content (schema MODEL_SCHEMA, plain Python types).

        Keys: ``schema``, ``fltune_version``, ``input_hash``, ``name``, ``boundary``, ``n_modes``,
        ``robot`` (Robot.to_dict()), ``modes`` (the ``boundary`` set), ``clamped_modes``,
        ``hub_modes``, ``rigid``, ``gravity``, ``fe_check``, ``warnings``. ``input_hash`` is
        recomputed from the embedded robot and n_modes (so a replaced robot stays consistent).
        """
        from fltune import __version__
        from fltune.fileio import to_plain

        robot_dict = self.robot.to_dict()
        out: dict[str, Any] = {
            "schema": MODEL_SCHEMA,
            "fltune_version": __version__,
            "input_hash": input_hash_of(self.robot, self.n_modes),
            "name": self.robot.name,
            "boundary": self.boundary,
            "n_modes": self.n_modes,
            "modes": [_mode_to_dict(m) for m in self.modes],
            "clamped_modes": [_mode_to_dict(m) for m in self.basis],
            "hub_modes": [_mode_to_dict(m) for m in self.hub_modes],
            "rigid": dataclasses.asdict(self.rigid),
            "gravity": _gravity_to_dict(self.gravity),
            "fe_check": self.extra.get("fe_check", {}),
            "warnings": list(self.extra.get("warnings", [])),
            "robot": robot_dict,
        }
        for k, v in self.extra.items():
            if k not in out and k not in ("warnings", "fe_check"):
                out[k] = v
        return to_plain(out)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<dict>") -> "Model":
        """Rebuild from :meth:`to_dict` output (re-validates the embedded robot).

        The stored numbers are reloaded as written (measured modes survive). Raises
        :class:`fltune.errors.InputError` on a wrong schema, a missing/ill-typed field or an
        ``input_hash`` that does not match the embedded robot.
        """
        return _model_from_dict(data, source)


# ----------------------------------------------------------------------------------------------
# building
# ----------------------------------------------------------------------------------------------

def input_hash_of(robot, n_modes: int) -> str:
    """``canonical_hash({"robot": robot.to_dict() without "requirements", "n_modes": n_modes})``.

    16 hex chars. The ``requirements`` section (verify thresholds) does not change the model, so
    editing a threshold in a model or parameter file does not invalidate it.
    """
    from fltune.fileio import canonical_hash
    rdict = {k: v for k, v in robot.to_dict().items() if k != "requirements"}
    return canonical_hash({"robot": rdict, "n_modes": int(n_modes)})


_GRIDS: dict = {}


def _curvature_grid(length_m: float) -> np.ndarray:
    """``linspace(0, L, 4001)``: where max |phi''| is searched (cached, read-only)."""
    g = _GRIDS.get(length_m)
    if g is None:
        g = np.linspace(0.0, length_m, 4001)
        g.flags.writeable = False
        if len(_GRIDS) < 64:
            _GRIDS[length_m] = g
    return g


#: every how many points of the 4001-point grid the curvature is first evaluated (then refined)
_COARSE = 16


def _max_abs_curvature(exact, length_m: float) -> float:
    """``max |phi''|`` over ``linspace(0, L, 4001)``: the same float, from a fraction of the points.

    ``|phi''|`` is evaluated every ``_COARSE`` points (both ends included). No grid point is more than
    ``_COARSE/2`` steps ``h`` from one of them, and ``|phi'''| <= beta^3 (|a| + |b| + |c| + |d|)`` on
    [0, L] (stable basis), so a grid point can exceed the coarse maximum only in an interval whose
    larger end is within ``beta^3 sum|coef| (_COARSE/2) h`` of it (plus a rounding allowance). Those
    intervals are evaluated point by point; the maximum over everything evaluated is the maximum over
    the whole grid (``tests/test_model_rebuild.py`` compares with the full evaluation)."""
    xx = _curvature_grid(length_m)
    n = xx.size
    step = _COARSE if (n - 1) % _COARSE == 0 else 1
    gc = np.abs(exact.derivative(np.ascontiguousarray(xx[::step]), 2))
    mc = float(np.max(gc))
    if step == 1 or not math.isfinite(mc):
        return mc
    b = abs(float(exact.beta_per_m))
    bound = b ** 3 * float(sum(abs(float(c)) for c in exact.stable)) * (step / 2) * (length_m / (n - 1))
    margin = bound * (1.0 + 1e-6) + 1e-9 * mc
    cand = np.flatnonzero(np.maximum(gc[:-1], gc[1:]) + margin >= mc)
    if cand.size == 0:
        return mc
    fine = (cand[:, None] * step + np.arange(1, step)[None, :]).ravel()
    gf = np.abs(exact.derivative(np.ascontiguousarray(xx[fine]), 2))
    return max(mc, float(np.max(gf)))


def _mode_quantities(beam, exact, robot, boundary: str, damping: float, fe_omega: float,
                     fe_ok: bool) -> Mode:
    from fltune.modal import gauss_legendre_nodes
    L = beam.length_m
    x, w = gauss_legendre_nodes(L)
    phi = exact.derivative(x, 0)
    phi_l = float(exact.derivative(L, 0))
    dphi_l = float(exact.derivative(L, 1))
    part = (beam.rho_a_kg_m * float(np.sum(w * x * phi)) + beam.tip_mass_kg * L * phi_l
            + beam.tip_inertia_kg_m2 * dphi_l)
    kstat = beam.rho_a_kg_m * float(np.sum(w * phi)) + beam.tip_mass_kg * phi_l
    xs = robot.strain_gauge.position_m
    h2 = robot.link.section.outer_fiber_m
    curv_s = float(exact.derivative(xs, 2))
    strain = h2 * curv_s
    cmax = _max_abs_curvature(exact, L)
    ratio = abs(curv_s) / cmax if cmax > 0 else float("nan")
    f = exact.frequency_hz
    return Mode(
        index=exact.index, lam=exact.lam, beta_per_m=exact.beta_per_m, omega_rad_s=exact.omega_rad_s,
        frequency_hz=f, damping_ratio=float(damping), coefficients=exact.coefficients,
        modal_mass_kg=1.0 / phi_l ** 2, participation=part, gravity_load_factor=kstat,
        strain_per_modal_coordinate=strain, tip_displacement_per_modal_coordinate=phi_l,
        tip_slope_per_modal_coordinate=dphi_l,
        fe_relative_difference=(abs(exact.omega_rad_s - fe_omega) / exact.omega_rad_s
                                if fe_ok else float("nan")),
        boundary=boundary, length_m=L, stable_coefficients=exact.stable,
        k_dyn=0.0 - part * strain, k_stat_strain=0.0 - robot.gravity_m_s2 * kstat * strain,
        gauge_curvature_ratio=ratio,
        fe_frequency_hz=fe_omega / (2 * math.pi) if fe_ok else None,
    )


def build_model(robot, n_modes: int = 3, fe_elements: int = FE_ELEMENTS, *, fe_check: bool = True) -> Model:
    """Robot description -> modal model (exact EB modes, FE cross-check, statics).

    Parameters
    ----------
    robot : fltune.robot.Robot
    n_modes : int
        Number of modes, 1..10 (default 3).
    fe_elements : int
        Hermite-cubic elements of the cross-check (default FE_ELEMENTS = 120).
    fe_check : bool
        Run the finite-element cross-check (default). ``False`` skips it (``fe_relative_difference``
        NaN, ``extra["fe_check"]["skipped"]`` true): for perturbed copies of a robot whose nominal
        model was cross-checked (verify's Monte Carlo), where the same exact frequency solver on a
        slightly different E, payload or damping gains nothing from a second method but costs ~40 %
        of the model build.

    Returns
    -------
    Model
        ``modes`` is the ``robot.boundary`` set; ``clamped_modes`` (the basis) and ``hub_modes``
        are always both computed. Warnings (gauge near a curvature node, FE mismatch) are in
        ``model.extra["warnings"]``.

    Raises
    ------
    InputError
        ``n_modes`` out of range.
    """
    from fltune.errors import InputError
    from fltune.modal import MAX_MODES, BeamData, exact_modes, fe_frequencies

    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) \
            or not 1 <= int(n_modes) <= MAX_MODES:
        raise InputError(f"must be an integer from 1 to {MAX_MODES}, got {n_modes!r}",
                         field="n_modes")
    n = int(n_modes)
    beam = BeamData.from_robot(robot)
    sets: dict[str, tuple[Mode, ...]] = {}
    fe_info: dict[str, Any] = {"method": "hermite-cubic, consistent mass, lumped payload",
                               "elements": int(fe_elements)}
    warnings: list[str] = []
    for bnd in ("clamped", "pinned-hub"):
        ex = exact_modes(beam, n, bnd)
        fe = fe_frequencies(beam, n, bnd, fe_elements) if fe_check else None
        sets[bnd] = _mode_set(beam, ex, robot, bnd, fe)
        if not fe_check:
            continue
        key = "clamped" if bnd == "clamped" else "pinned_hub"
        fe_info[key] = [m.fe_relative_difference for m in sets[bnd]]
        for m in sets[bnd]:
            if m.fe_relative_difference > FE_WARN:
                warnings.append(f"{bnd} mode {m.index + 1}: exact and finite-element frequencies "
                                f"differ by {m.fe_relative_difference:.1e} (> {FE_WARN:g})")
    if fe_check:
        fe_info["max_relative_difference"] = max(fe_info["clamped"] + fe_info["pinned_hub"])
    else:
        fe_info["skipped"] = True
    return _assemble(robot, beam, n, sets["clamped"], sets["pinned-hub"], warnings, fe_info)


def rebuild_model(reference: Model, robot) -> Model:
    """The model of ``robot``, a perturbed copy of ``reference.robot``, reusing what the change leaves.

    Equal to ``build_model(robot, len(reference.basis), fe_check=False)`` in every field (the same
    code computes what is recomputed; ``tests/test_model_rebuild.py`` compares both ways on every
    robustness corner and Monte Carlo sample), but a mode set whose shapes the change does not touch
    is taken from ``reference``:

    - the clamped-payload shapes depend on L, rhoA, the payload mass M and inertia J, the gauge
      position and fibre distance and g; the pinned-hub shapes also on ``J_h = hub inertia + rotor
      inertia N^2``. A change of E only scales every omega (``omega = lambda^2 sqrt(EI/(rhoA L^4))``,
      the same lambda and shapes), of the damping only the ``zeta_j``; joint friction, the delay and
      the gauge scale change no mode at all;
    - the rigid body, the statics (eqs. 13-15), the warnings and the input hash are always
      recomputed (they are cheap);
    - a set whose shapes do change is solved again by :func:`fltune.modal.exact_modes`; no
      finite-element cross-check (as ``fe_check=False``).

    Parameters
    ----------
    reference : Model
        A :func:`build_model` result (geometry modes; a reloaded model with measured modes is not a
        reference: then this is plain ``build_model``).
    robot : fltune.robot.Robot
        The perturbed robot (same number of modes as ``reference``).

    Returns
    -------
    Model
    """
    from fltune.modal import BeamData, exact_modes

    n = len(reference.basis)
    ref_sets = {"clamped": tuple(reference.basis), "pinned-hub": tuple(reference.hub_modes)}
    if not all(len(v) == n and all(m.source == "geometry" and m.length_m for m in v)
               for v in ref_sets.values()):
        return build_model(robot, n, fe_check=False)
    beam = BeamData.from_robot(robot)
    ref_beam = BeamData.from_robot(reference.robot)
    sets: dict[str, tuple[Mode, ...]] = {}
    for bnd, ref in ref_sets.items():
        if _shape_key(ref_beam, reference.robot, bnd) == _shape_key(beam, robot, bnd):
            sets[bnd] = tuple(_with_frequency_and_damping(m, beam, robot) for m in ref)
        else:
            sets[bnd] = _mode_set(beam, exact_modes(beam, n, bnd), robot, bnd, None)
    fe_info = {"method": "hermite-cubic, consistent mass, lumped payload", "elements": int(FE_ELEMENTS),
               "skipped": True}
    return _assemble(robot, beam, n, sets["clamped"], sets["pinned-hub"], [], fe_info)


def _shape_key(beam, robot, boundary: str) -> tuple:
    """Every input of one mode set's shapes and shape-derived quantities (not E, not the damping)."""
    key = (beam.length_m, beam.rho_a_kg_m, beam.tip_mass_kg, beam.tip_inertia_kg_m2,
           float(robot.strain_gauge.position_m), float(robot.link.section.outer_fiber_m),
           float(robot.gravity_m_s2))
    return key + ((beam.hub_inertia_kg_m2,) if boundary == "pinned-hub" else ())


def _with_frequency_and_damping(m: Mode, beam, robot) -> Mode:
    """``m`` (same shape) with the omega of ``beam``'s EI and the damping of ``robot``, as
    :func:`fltune.modal.exact_modes` and :func:`_mode_quantities` compute them (no FE data)."""
    w = float(np.float64(m.lam) ** 2 * beam.omega_scale_rad_s)
    return dataclasses.replace(m, omega_rad_s=w, frequency_hz=w / (2.0 * math.pi),
                               damping_ratio=float(robot.link.damping_for_mode(m.index)),
                               fe_relative_difference=float("nan"), fe_frequency_hz=None,
                               pinned_hub_frequency_hz=None)


def _mode_set(beam, ex, robot, bnd: str, fe) -> tuple[Mode, ...]:
    """The :class:`Mode` records of one boundary set from its exact modes (``fe``: the FE
    frequencies of the cross-check, or None)."""
    link = robot.link
    return tuple(_mode_quantities(beam, e, robot, bnd, link.damping_for_mode(e.index),
                                  float(fe[e.index]) if fe is not None else math.nan, fe is not None)
                 for e in ex)


def _assemble(robot, beam, n: int, clamped: tuple[Mode, ...], hub: tuple[Mode, ...],
              warnings: list[str], fe_info: dict) -> Model:
    """Rigid body, statics (eqs. 13-15), gauge warnings and the :class:`Model` from the two mode sets."""
    from fltune.errors import InputError
    from fltune import __version__
    from fltune import statics as st

    link = robot.link
    L = beam.length_m
    clamped = tuple(dataclasses.replace(c, pinned_hub_frequency_hz=h.frequency_hz)
                    for c, h in zip(clamped, hub))
    xs = robot.strain_gauge.position_m
    for m in clamped:
        if m.gauge_curvature_ratio < CURVATURE_NODE_RATIO:
            warnings.append(
                f"mode {m.index + 1} ({m.frequency_hz:.4g} Hz): the strain gauge at x_s = {xs:g} m "
                f"sits near a curvature node (|phi''(x_s)| = {100 * m.gauge_curvature_ratio:.1f} % "
                f"of max |phi''| on the link, criterion < {100 * CURVATURE_NODE_RATIO:g} %): "
                f"the gauge barely sees this mode")

    # rigid body
    j_link = beam.rho_a_kg_m * L ** 3 / 3.0
    j_pay = beam.tip_mass_kg * L ** 2 + beam.tip_inertia_kg_m2
    j_rot = robot.joint.reflected_rotor_inertia_kg_m2
    j_hub = robot.joint.hub_inertia_kg_m2
    rigid = RigidBody(
        inertia_kg_m2=j_hub + j_rot + j_link + j_pay,
        gravity_torque_nm=(beam.link_mass_kg * L / 2.0 + beam.tip_mass_kg * L) * robot.gravity_m_s2,
        link_inertia_kg_m2=j_link, reflected_rotor_inertia_kg_m2=j_rot, hub_inertia_kg_m2=j_hub,
        payload_inertia_kg_m2=j_pay, mass_kg=beam.link_mass_kg + beam.tip_mass_kg)

    # statics (eqs. 13-15)
    sb = st.StaticBeam.from_robot(robot)
    w0 = st.tip_deflection(sb, 0.0)
    if not abs(w0) < LARGE_DEFLECTION_ERROR * L:
        raise InputError(f"gravity would deflect the tip by {w0:.4g} m on a {L:g} m link: far beyond "
                         f"the small-deflection model (stiffen link.section, lighten payload.mass "
                         f"or set gravity: 0 for a horizontal arm)", field="link.section",
                         source=robot.source)
    if abs(w0) > LARGE_DEFLECTION_WARN * L:
        warnings.append(f"static tip deflection {w0 * 1e3:.3g} mm is {100 * abs(w0) / L:.1f} % of the "
                        f"link length (> {100 * LARGE_DEFLECTION_WARN:g} %): small-deflection "
                        f"statics and modes lose accuracy")
    th, off = st.offset_table(w0, L, robot.joint.range_rad, st.TABLE_POINTS)
    c = st.first_order_coefficient(w0, L)
    eta = st.modal_static_coordinates([m.omega_rad_s for m in clamped],
                                      [m.gravity_load_factor for m in clamped],
                                      robot.gravity_m_s2, 0.0)
    grav = GravityDeflection(
        tip_deflection_m=w0, tip_slope_rad=st.tip_slope(sb, 0.0),
        static_strain_at_gauge=st.static_strain(sb, xs, link.section.outer_fiber_m, 0.0),
        joint_offset_rad=float(st.joint_offset(0.0, w0, L)), coefficient_rad=c,
        first_order_max_error_rad=float(np.max(np.abs(off - c * np.cos(th)))),
        table_theta_rad=tuple(float(v) for v in th), table_offset_rad=tuple(float(v) for v in off),
        length_m=L,
        modal_tip_deflection_m=float(sum(e * m.tip_displacement_per_modal_coordinate
                                         for e, m in zip(eta, clamped))),
        modal_coordinates=tuple(float(v) for v in eta),
        tip_error_without_compensation_m=L * abs(math.atan(w0 / L)),
    )
    try:
        ihash = input_hash_of(robot, n)
    except NotImplementedError:  # pragma: no cover - robot.to_dict not available
        ihash = ""
    modes = clamped if robot.boundary == "clamped" else hub
    return Model(robot=robot, modes=modes, rigid=rigid, gravity=grav, boundary=robot.boundary,
                 clamped_modes=clamped, hub_modes=hub, fltune_version=__version__,
                 input_hash=ihash, extra={"warnings": warnings, "fe_check": fe_info})


# ----------------------------------------------------------------------------------------------
# (de)serialisation
# ----------------------------------------------------------------------------------------------

_MODE_FIRST = ("index", "frequency_hz", "omega_rad_s", "damping_ratio",
               "strain_per_modal_coordinate")


def _mode_to_dict(m: Mode) -> dict[str, Any]:
    d = dataclasses.asdict(m)
    out = {k: d.pop(k) for k in _MODE_FIRST}
    out.update(d)
    L = m.length_m
    if L:
        xs = np.linspace(0.0, L, SHAPE_SAMPLES)
        out["shape_samples"] = {"x_m": [float(v) for v in xs],
                                "phi": [float(v) for v in m.shape(xs)]}
    return out


def _gravity_to_dict(g: GravityDeflection) -> dict[str, Any]:
    return dataclasses.asdict(g)


def _fail(source: str, fld: str, msg: str):
    from fltune.errors import InputError
    return InputError(msg, field=fld, source=source)


def _take(cls, d: Any, source: str, path: str, tuples: tuple[str, ...] = ()):
    """Instantiate dataclass ``cls`` from mapping ``d`` (unknown keys ignored: derived data)."""
    if not isinstance(d, dict):
        raise _fail(source, path, f"must be a mapping, got {type(d).__name__}")
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name in d:
            v = d[f.name]
            if f.name in tuples and v is not None:
                if not isinstance(v, (list, tuple)):
                    raise _fail(source, f"{path}.{f.name}", f"must be a list, got {v!r}")
                try:
                    v = tuple(float(x) for x in v)
                except (TypeError, ValueError):
                    raise _fail(source, f"{path}.{f.name}",
                                f"must be a list of numbers, got {v!r}"[:200]) from None
            kwargs[f.name] = v
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise _fail(source, f"{path}.{f.name}", "missing (not a model written by fltune identify?)")
    for k, v in kwargs.items():
        x = nonfinite_from_text(v)                  # JSON non-finite floats ("inf", "nan", ...)
        if x is not None:
            kwargs[k] = x
    for f in dataclasses.fields(cls):
        if f.name in kwargs and f.name not in tuples:
            kwargs[f.name] = _check_number(kwargs[f.name], f, source, f"{path}.{f.name}")
        elif f.name in kwargs and kwargs[f.name] is not None:
            for i, x in enumerate(kwargs[f.name]):
                if not math.isfinite(x):
                    raise _fail(source, f"{path}.{f.name}[{i}]", f"must be a finite number, got {x!r}")
    try:
        return cls(**kwargs)
    except TypeError as exc:  # pragma: no cover - defensive
        raise _fail(source, path, f"bad field ({exc})") from None


def _check_number(v: Any, f, source: str, path: str) -> Any:
    """Type check of one numeric dataclass field read from a model file.

    ``int`` fields need an integer; ``float`` fields a real number, finite unless the field's own
    default is NaN (derived diagnostics); ``float | None`` fields a finite number or null.
    Other fields are returned unchanged.
    """
    ftype = str(f.type).replace(" ", "")
    if ftype == "int":
        if isinstance(v, bool) or not isinstance(v, int):
            raise _fail(source, path, f"must be an integer, got {v!r}")
        return v
    if ftype not in ("float", "float|None"):
        return v
    if v is None and ftype == "float|None":
        return v
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _fail(source, path, f"must be a number, got {v!r}")
    v = float(v)
    nan_default = isinstance(f.default, float) and math.isnan(f.default)
    if not math.isfinite(v) and not (nan_default and math.isnan(v)):
        raise _fail(source, path, f"must be a finite number, got {v!r}")
    return v


def _check_mode_ranges(ms: tuple[Mode, ...], source: str, key: str) -> None:
    """Physical ranges of the reloaded per-mode numbers (a hand-edited model file)."""
    for i, m in enumerate(ms):
        if not m.frequency_hz > 0.0:
            raise _fail(source, f"{key}[{i}].frequency_hz",
                        f"must be a positive frequency in Hz, got {m.frequency_hz!r}")
        if not m.omega_rad_s > 0.0:
            raise _fail(source, f"{key}[{i}].omega_rad_s",
                        f"must be a positive angular frequency in rad/s, got {m.omega_rad_s!r}")
        if abs(m.omega_rad_s - 2.0 * math.pi * m.frequency_hz) > 1e-9 * m.omega_rad_s:
            raise _fail(source, f"{key}[{i}].frequency_hz",
                        f"must equal omega_rad_s / (2 pi) = {m.omega_rad_s / (2.0 * math.pi)!r} Hz "
                        f"(the model was hand-edited? calibrate with fltune identify --strain-log), "
                        f"got {m.frequency_hz!r}")
        if not 0.0 <= m.damping_ratio < 1.0:
            raise _fail(source, f"{key}[{i}].damping_ratio",
                        f"must be in [0, 1), got {m.damping_ratio!r}")
    for i in range(1, len(ms)):
        if not ms[i].frequency_hz > ms[i - 1].frequency_hz:
            raise _fail(source, f"{key}[{i}].frequency_hz",
                        f"must increase with the mode index (above {ms[i - 1].frequency_hz!r} Hz), "
                        f"got {ms[i].frequency_hz!r}")


def _model_from_dict(data: dict[str, Any], source: str) -> Model:
    from fltune.robot import robot_from_dict

    if not isinstance(data, dict):
        raise _fail(source, "", f"must be a mapping, got {type(data).__name__}")
    schema = data.get("schema")
    if schema != MODEL_SCHEMA:
        raise _fail(source, "schema", f"must be {MODEL_SCHEMA!r}, got {schema!r}")
    if "robot" not in data:
        raise _fail(source, "robot", "missing (the model embeds its robot description)")
    robot = robot_from_dict(data["robot"], f"{source} (robot)")

    def modes(key: str, required: bool) -> tuple[Mode, ...]:
        lst = data.get(key)
        if lst is None and not required:
            return ()
        if not isinstance(lst, list) or not lst:
            raise _fail(source, key, f"must be a non-empty list of modes, got {lst!r}")
        return tuple(_take(Mode, m, source, f"{key}[{i}]",
                           ("coefficients", "stable_coefficients")) for i, m in enumerate(lst))

    ms = modes("modes", True)
    clamped = modes("clamped_modes", False) or (ms if data.get("boundary", "clamped") == "clamped"
                                                else ())
    hub = modes("hub_modes", False)
    for key, lst in (("modes", ms), ("clamped_modes", clamped), ("hub_modes", hub)):
        _check_mode_ranges(lst, source, key)
    expected = input_hash_of(robot, len(ms))
    got = data.get("input_hash")
    if got != expected:
        raise _fail(source, "input_hash",
                    f"does not match the embedded robot and n_modes (expected {expected}, got "
                    f"{got!r}): the robot section was edited; re-run fltune identify")
    rigid = _take(RigidBody, data.get("rigid"), source, "rigid")
    if not rigid.inertia_kg_m2 > 0.0:
        raise _fail(source, "rigid.inertia_kg_m2",
                    f"must be a positive inertia in kg m^2, got {rigid.inertia_kg_m2!r}")
    grav = _take(GravityDeflection, data.get("gravity"), source, "gravity",
                 ("table_theta_rad", "table_offset_rad", "modal_coordinates"))
    known = {"schema", "fltune_version", "input_hash", "name", "boundary", "n_modes", "modes",
             "clamped_modes", "hub_modes", "rigid", "gravity", "robot", "fe_check", "warnings"}
    extra = {"warnings": list(data.get("warnings") or []), "fe_check": data.get("fe_check") or {}}
    extra.update({k: v for k, v in data.items() if k not in known})
    return Model(robot=robot, modes=ms, rigid=rigid, gravity=grav,
                 boundary=str(data.get("boundary", robot.boundary)), clamped_modes=clamped,
                 hub_modes=hub, fltune_version=str(data.get("fltune_version", "")),
                 input_hash=expected, extra=extra)


def load_model(path) -> Model:
    """Read a model file written by ``fltune identify`` (or a robot file, identified on the fly).

    A file with ``schema: fltune-model/1`` is a model (reloaded, see :meth:`Model.from_dict`);
    a file without ``schema`` is treated as a robot description and identified with 3 modes.
    """
    from fltune.errors import InputError
    from fltune.fileio import read_yaml
    from fltune.robot import robot_from_dict

    data = read_yaml(path)
    if "schema" in data:
        return Model.from_dict(data, str(path))
    if "link" not in data and ({"modes", "input_hash", "robot"} & set(data)):
        raise InputError(f"missing: a model file written by fltune identify starts with "
                         f"schema: {MODEL_SCHEMA} (a robot file has a link section)",
                         field="schema", source=str(path))
    return build_model(robot_from_dict(data, str(path)))
