"""The exponential integrator (fltune/sim/exponential.py, ``integrator="etd"``, the default) against
closed forms and an independent fine reference.

- Linear plant (no gravity, no friction, no contact; joint free or clamped): one control period of
  the exponential step equals ``expm(T A) x`` of a linear model assembled here from the modal
  constants, to round-off.
- Paper recipe with its bench effects (envelope, current loop, Stribeck, end stops), fl-vb-psmc:
  the error of the default step against the RK4 scheme at 4x its default sub-steps (the same plant:
  v_eps held), in theta, eta, strain, tip, contact force, its per-period sub-step maxima and the
  impulse, for free motion, a collision and a human push, at 1, 3 and 6 modes. Bounds fixed by the
  instruments, before the run: half an encoder count (2.07e-5 rad) for theta, 10 um for the tip;
  0.1 % of the run's peak for eta and the strain (a strain-gauge chain's accuracy); 1 N (1 % of the
  100 N impact) for the contact force and its maxima; 1e-3 N s for the impulse (of ~10 N s). The RK4 scheme's own error at its default step is printed beside it; it is
  smaller (its step is 5-10x shorter): see docs/simulator.md, "Integration step".
"""

from __future__ import annotations

import dataclasses
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

from fltune.sim import Obstacle, Push, Scenario, simulate
from fltune.sim.scenario import SensorOptions

RECIPE = Path(__file__).resolve().parents[1] / "recipes" / "paper-al-beam.yaml"
needs_cc = pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler")


def _linear_model_matrix(pp, with_current_loop: bool) -> np.ndarray:
    """A of x' = A [x; tau] for the linear plant, from the modal constants (not from the code's L)."""
    n, nq = pp.n, pp.n + 1
    M = np.block([[np.array([[pp.m_rr0]]), pp.m_rf[None, :]], [pp.m_rf[:, None], pp.M_ff]])
    K = np.diag(np.concatenate([[0.0], pp.omega2]))
    C = np.diag(np.concatenate([[pp.b_visc], pp.dmp]))
    nx = 2 * nq + int(with_current_loop)
    A = np.zeros((nx + 1, nx + 1))
    A[:nq, nq:2 * nq] = np.eye(nq)
    Mi = np.linalg.inv(M)
    A[nq:2 * nq, :nq] = -Mi @ K
    A[nq:2 * nq, nq:2 * nq] = -Mi @ C
    b = np.zeros(nq)
    b[0] = 1.0
    if with_current_loop:
        A[nq:2 * nq, 2 * nq] = Mi @ b
        A[2 * nq, 2 * nq], A[2 * nq, nx] = -pp.omega_c, pp.omega_c
    else:
        A[nq:2 * nq, nx] = Mi @ b
    return A


@pytest.mark.parametrize("clamped", [False, True])
@pytest.mark.parametrize("substeps", [1, 3])
def test_linear_plant_step_is_expm_of_the_period(clamped, substeps):
    from fltune.model import build_model
    from fltune.robot import load_robot
    from fltune.sim.dynamics import build_plant, plant_params
    from fltune.sim.effects import PlantEffects
    from fltune.sim.exponential import exp_layout, exp_vector
    model = build_model(load_robot(RECIPE), n_modes=3)
    ef = PlantEffects(current_loop=True)
    pp = plant_params(model, None, dataclasses.replace(ef), 0.0)
    pp = dataclasses.replace(pp, grav_r=0.0, k_g=0.0 * pp.k_g, f_coul=0.0, b_visc=0.3,
                             m_rr0=1e7 if clamped else pp.m_rr0, omega_c=2 * math.pi * 1000.0)
    T = 1e-3
    pl = build_plant(3, 0, 0, T, substeps, effects=ef, integrator="etd")
    lay = exp_layout(3, ef, 0)
    ev = np.concatenate([exp_vector(pp, T / substeps, lay), exp_vector(pp, T / substeps, lay)])
    rng = np.random.default_rng(7)
    A = _linear_model_matrix(pp, True)
    for scale in (1e-9, 1e-10):          # the plant's quadratic terms are below round-off here
        x0 = scale * rng.normal(size=pl.nx)
        tau = scale * 3.0
        got = np.asarray(pl.step(x0, tau, [], [], [], pp.vector(), ev)).ravel()
        want = (expm(T * A) @ np.concatenate([x0, [tau]]))[:pl.nx]
        assert np.max(np.abs(got - want)) <= 1e-14 * np.max(np.abs(want))


def _paper(n):
    from fltune.control import make_controller
    from fltune.model import build_model
    from fltune.params import ControllerParams
    from fltune.robot import load_robot
    robot = load_robot(RECIPE)
    model = build_model(robot, n_modes=n)
    return model, (lambda: make_controller("fl-vb-psmc", ControllerParams.from_robot(robot, model)))


def _scenario(kind: str, duration: float) -> Scenario:
    ref = lambda t: 0.0 if t < 0.05 else 1.0              # noqa: E731
    sens = SensorOptions(quantise_encoder=False)          # a count flip is not an integration error
    obstacles, pushes = (), ()
    if kind == "collision":
        obstacles = (Obstacle(angle_rad=0.6, position_m=0.5, t_on_s=0.0, t_off_s=4.0),)
    elif kind == "push":
        pushes = (Push(0.4, 0.35, 0.6, lambda t: 8.0 * math.sin(12.0 * t)),)
    return Scenario(duration_s=duration, reference=ref, name=kind, obstacles=obstacles,
                    pushes=pushes, sensors=sens)


def _errors(a, b) -> dict:
    out = {}
    for key in ("theta", "eta", "strain_true", "tip_y", "contact_force", "contact_force_substep_max",
                "contact_impulse"):
        out[key] = float(np.max(np.abs(np.asarray(getattr(a, key)) - np.asarray(getattr(b, key))),
                                initial=0.0))
    return out


BOUNDS = {"theta": 1.0e-5, "eta": 1e-3, "strain_true": 1e-3, "tip_y": 1e-5, "contact_force": 1.0,
          "contact_force_substep_max": 1.0, "contact_impulse": 1e-3}
RELATIVE = ("eta", "strain_true")     # bound x the run's peak


@needs_cc
@pytest.mark.parametrize("n, kind", [(1, "collision"), (3, "collision"), (6, "collision"),
                                     (3, "free"), (3, "push"), (1, "push"), (6, "free")])
def test_default_step_against_a_fine_reference(n, kind):
    from fltune.sim.prepared import prepare
    model, ctrl = _paper(n)
    scen = _scenario(kind, 0.9)
    prep_rk = prepare(model, ctrl(), scen, integrator="rk4")
    v_eps = prep_rk.pp.v_eps                      # hold the plant: v_eps is tied to the RK4 step
    kw = dict(method="compiled", friction_velocity_rad_s=v_eps)
    new = simulate(model, ctrl(), scen, **kw)
    old = simulate(model, ctrl(), scen, integrator="rk4", **kw)
    fine = simulate(model, ctrl(), scen, integrator="rk4",
                    substeps=(4 * old.substeps_free, 4 * old.substeps), **kw)
    e_new, e_old = _errors(new, fine), _errors(old, fine)
    bounds = dict(BOUNDS)
    for key in RELATIVE:
        bounds[key] = BOUNDS[key] * float(np.max(np.abs(getattr(fine, key))))
    print(f"\n{n} modes, {kind}: etd {new.substeps_free}/{new.substeps}, rk4 {old.substeps_free}/"
          f"{old.substeps}")
    for key in e_new:
        print(f"  {key:28s} etd {e_new[key]:.2e}   rk4 {e_old[key]:.2e}   bound {bounds[key]:.1e}")
    if kind == "collision":
        assert fine.contact_force.max() > 50.0 and fine.contact_impulse[-1] > 1.0   # it hit
    for key, bound in bounds.items():
        assert e_new[key] < bound, key


@needs_cc
def test_backlash_plant_is_integrated_by_rk4():
    """Gear backlash is not in the exponential step's linear part (review F1: on steel-strip-long the
    exponential step at 1 sub-step was 2e-2 rad off and flipped verdicts): ``prepare`` integrates such a
    plant by RK4, so asking for "etd" gives the RK4 run bit for bit, and that run is converged."""
    from fltune.control import make_controller
    from fltune.model import build_model
    from fltune.params import ControllerParams
    from fltune.robot import load_robot
    from fltune.sim.prepared import prepare
    robot = load_robot(RECIPE.parent / "steel-strip-long.yaml")
    assert robot.joint.backlash_rad and robot.joint.backlash_rad > 0
    from fltune.stages.design import design_parameters
    model = build_model(robot, n_modes=2)
    cp = ControllerParams.from_design_dict(design_parameters(model))      # the recipe gives no PID
    ctrl = lambda: make_controller("fl-vb-psmc", cp)                       # noqa: E731
    scen = _scenario("free", 0.6)
    assert prepare(model, ctrl(), scen).integrator == "rk4"
    etd = simulate(model, ctrl(), scen, method="compiled")
    rk4 = simulate(model, ctrl(), scen, method="compiled", integrator="rk4")
    assert np.array_equal(etd.theta, rk4.theta) and np.array_equal(etd.strain_true, rk4.strain_true)
    fine = simulate(model, ctrl(), scen, method="compiled", integrator="rk4",
                    substeps=(4 * rk4.substeps_free, 4 * rk4.substeps),
                    friction_velocity_rad_s=prepare(model, ctrl(), scen).pp.v_eps)
    err = float(np.max(np.abs(etd.theta - fine.theta)))
    print(f"\nsteel-strip-long (backlash), theta error of the default run against RK4 x4: {err:.2e} rad")
    assert err < 1e-4            # the exponential step at 1 sub-step was 2e-2 rad off here (review F1)


@needs_cc
def test_end_stop_hit_against_a_fine_reference():
    """The joint driven into its end stop (the stop spring is in the remainder, against the hub side's
    inertia): the sub-steps in or at the stop run the RK4 pieces, and the run stays within the bounds."""
    from fltune.sim.prepared import prepare
    model, ctrl = _paper(3)
    hi = model.robot.joint.range_rad[1]
    ref = lambda t: hi - 0.3 if t < 0.05 else hi + 0.05     # noqa: E731  (asks past the stop)
    scen = Scenario(duration_s=1.5, reference=ref, name="stop", initial_theta_rad=hi - 0.3,
                    sensors=SensorOptions(quantise_encoder=False))
    v_eps = prepare(model, ctrl(), scen, integrator="rk4").pp.v_eps
    kw = dict(method="compiled", friction_velocity_rad_s=v_eps)
    new = simulate(model, ctrl(), scen, **kw)
    old = simulate(model, ctrl(), scen, integrator="rk4", **kw)
    fine = simulate(model, ctrl(), scen, integrator="rk4",
                    substeps=(4 * old.substeps_free, 4 * old.substeps), **kw)
    assert fine.theta.max() > hi + 1e-4                      # it entered the stop
    e_new, e_old = _errors(new, fine), _errors(old, fine)
    print(f"\nend stop: theta etd {e_new['theta']:.2e} rk4 {e_old['theta']:.2e}; tip etd "
          f"{e_new['tip_y']:.2e} rk4 {e_old['tip_y']:.2e}")
    # the stop is stiff against the hub side's inertia: there the exponential step runs the RK4 pieces,
    # so its error is the RK4 scheme's at its default step (before: 2-40x larger, review F2)
    assert e_new["theta"] <= 1.5 * e_old["theta"] + 1e-7 and e_new["tip_y"] < BOUNDS["tip_y"]
