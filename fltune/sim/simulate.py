"""Closed-loop simulation: dispatch (``simulate``) and the reference loop (ground truth).

Per control sample k (period T, instants ``t_k = k T``):

1. sensors from the plant state ``x_k``: encoder ``theta_m = r * floor(theta/r + 1/2)`` (r the encoder
   resolution, when quantised), strain ``eps_m = quantise(sum_j s_j eta_j + bias + noise_k)``;
2. obstacles placed at this sample choose the side they block (ahead of the link -> they block
   increasing angle);
3. ``tau_cmd = controller.step(theta_d(t_k), theta_m, eps_m)``;
4. actuator: ``tau_applied = clamp(tau_cmd(k - d), +-peak_torque)`` (d = ``delay_samples``, commands
   before t_0 are 0), held constant over ``[t_k, t_k+1)`` (zero-order hold), as are the obstacle on/off
   state and the push forces;
5. the plant is integrated over the period (exponential ETD-RK4 by default, fixed-step RK4 with
   ``integrator="rk4"``): ``substeps_free`` steps or, when an active obstacle is within reach
   (``near_contact``: ``side*s + 3 T |s_dot| + 1 mm > 0`` with ``s`` the arc coordinate of the link
   relative to the stop), ``substeps`` steps sized by the stiff contact spring as well (RK4: ``omega_max h <= 0.1`` free, ``<= 0.2`` with the contact
   springs; exponential: docs/simulator.md, "Integration step").

The reference loop (reference.py) calls the Python controller object and a CasADi plant-step function
once per sample; the fast path (fast.py) and the compiled loop (compiled.py) run the same order in
generated code. All three start from :func:`fltune.sim.prepared.prepare`; this module dispatches.
"""

from __future__ import annotations

from fltune.errors import InputError

from .prepared import (FREE_OMEGA_H, NEAR_MARGIN_M, NEAR_PERIODS, Prepared, _dot, _result,  # noqa: F401
                       controller_sample_rate, initial_state, near_contact, post_outputs, prepare,
                       quantise)
from .reference import simulate_reference
from .results import SimResult
from .scenario import Scenario

__all__ = ["simulate", "simulate_reference", "prepare", "Prepared", "quantise"]


def simulate(model, controller, scenario: Scenario, *, method: str = "auto",
             substeps: int | None = None, friction_velocity_rad_s: float | None = None,
             integrator: str = "etd") -> SimResult:
    """Simulate the closed loop of ``controller`` on the flexible link of ``model``.

    Parameters
    ----------
    model : fltune.model.Model
        Plant: ``model.basis`` modes (eq. 2) and ``model.robot``.
    controller : object
        ``reset(theta)``, ``step(theta_d, theta, strain) -> torque`` (N m), optional ``signals``,
        ``name``, ``params`` (fltune.control controllers).
    scenario : Scenario
    method : {"auto", "compiled", "fast", "reference"}
        "compiled": the whole scenario as one call of a compiled C loop (fltune.sim.compiled; needs a
        C compiler and an fltune.control variant); "fast": chunks of the same generated sample
        function called from Python (CasADi virtual machine without a compiler); "reference":
        Python loop; "auto": compiled when a compiler is present, else fast, else reference.
    substeps : int or (int, int), optional
        Integrator sub-steps per control period: one number for every period, or ``(free,
        contact)``; default for "etd" :func:`fltune.sim.dynamics.etd_substeps` /
        :func:`~fltune.sim.dynamics.etd_contact_substeps`, for "rk4"
        :func:`fltune.sim.dynamics.default_substeps` without / with the obstacles' springs.
    friction_velocity_rad_s : float, optional
        v_eps of the Coulomb regularisation ``F_c tanh(theta_dot/v_eps)``.
    integrator : {"etd", "rk4"}
        "etd" (default): exponential Krogstad ETD-RK4 with the plant linearised at q = 0 exact
        (fltune.sim.exponential), RK4 pieces in sub-steps with an event (contact onset or
        separation, friction knee, envelope limit); "rk4": the fixed-step RK4 of earlier versions
        (docs/simulator.md, "Integration step").

    Returns
    -------
    SimResult
    """
    if method not in ("auto", "compiled", "fast", "reference"):
        raise InputError(f"must be 'auto', 'compiled', 'fast' or 'reference', got {method!r}",
                         field="method")
    if method in ("auto", "compiled"):
        from .compiled import compiled_available, simulate_compiled
        from .fast_controllers import mirror_for
        mirror = mirror_for(controller)
        if method == "compiled" and mirror is None:
            raise InputError(f"no compiled loop for controller {getattr(controller, 'name', controller)!r}",
                             field="method")
        if method == "compiled" and not compiled_available():
            raise InputError("needs a C compiler ($CC or gcc on PATH, FLTUNE_SIM_COMPILE not 0); "
                             "use method='fast'", field="method")
        if mirror is not None and compiled_available():
            res = simulate_compiled(model, controller, scenario, mirror, substeps=substeps,
                                    friction_velocity_rad_s=friction_velocity_rad_s, integrator=integrator)
            if res is not None:
                return res
            if method == "compiled":
                raise InputError("the compiled loop could not be built here (compiler failed); "
                                 "use method='fast'", field="method")
    if method in ("auto", "fast"):
        from .fast_controllers import mirror_for
        mirror = mirror_for(controller)
        if mirror is None:
            if method == "fast":
                raise InputError(f"no fast-path mirror for controller {getattr(controller, 'name', controller)!r}",
                                 field="method")
        else:
            from .fast import simulate_fast
            return simulate_fast(model, controller, scenario, mirror, substeps=substeps,
                                 friction_velocity_rad_s=friction_velocity_rad_s, integrator=integrator)
    return simulate_reference(model, controller, scenario, substeps=substeps,
                              friction_velocity_rad_s=friction_velocity_rad_s, integrator=integrator)
