"""The simulation result: time series on the control grid (numpy arrays)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["SimResult"]


@dataclass
class SimResult:
    """Closed-loop time series, one row per control instant ``t_k = k T`` (k = 0..N).

    Plant quantities are the state at ``t_k`` (before the torque computed at ``t_k`` acts);
    ``torque_applied[k]`` is held over ``[t_k, t_k+1)``.

    Attributes
    ----------
    t : s; theta, theta_dot : joint angle (true, rad) and rate (rad/s); eta : (N+1, n) modal
    coordinates (sqrt(kg) m); theta_meas : encoder reading (rad); strain : measured strain at the
    gauge; strain_true : noise-free strain; tip_x, tip_y : tip position in the world (m) including
    deflection; tip_angle : atan2(tip_y, tip_x) (rad); tip_deflection : w(L) (m); theta_d : reference
    (rad); torque_cmd : controller output (N m); torque_applied : after delay and peak clamp (N m);
    contact_force : total obstacle force (N, >= 0); contact_forces : (N+1, n_obs);
    external_force : total push force (N); proxy_angle, v_c : controller signals (NaN if absent);
    signals : every signal the controller exposes, as arrays; energy : plant total energy (J);
    method : "fast" | "reference"; substeps, substeps_free : RK4 steps per control period
    near an active obstacle / otherwise (``signals['fine_step']`` marks the periods that used the former).

    Contact force as a load cell measures it (integrated with the plant at every RK4 sub-step, never
    only at the control instants; all zero without obstacles):
    contact_force_filtered : the total contact force through the load cell + DAQ low-pass
    (``Scenario.sensors.load_cell_bandwidth_hz``, ``load_cell_damping_ratio``) at ``t_k``, N;
    contact_impulse : ``int_0^t_k F dt`` of the total contact force, N s;
    contact_force_substep_max : max of the raw total force over ``[t_k, t_k+1]`` (its start and every
    sub-step end), N; contact_force_filtered_substep_max : the same for the filtered force, N.
    """
    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    eta: np.ndarray
    theta_meas: np.ndarray
    strain: np.ndarray
    strain_true: np.ndarray
    tip_x: np.ndarray
    tip_y: np.ndarray
    tip_angle: np.ndarray
    tip_deflection: np.ndarray
    theta_d: np.ndarray
    torque_cmd: np.ndarray
    torque_applied: np.ndarray
    contact_force: np.ndarray
    contact_forces: np.ndarray
    external_force: np.ndarray
    proxy_angle: np.ndarray
    v_c: np.ndarray
    energy: np.ndarray
    signals: dict = field(default_factory=dict)
    method: str = "reference"
    substeps: int = 1            # RK4 steps per period near contact
    substeps_free: int = 1       # RK4 steps per period in free motion
    eta_dot: np.ndarray | None = None
    contact_force_filtered: np.ndarray | None = None
    contact_impulse: np.ndarray | None = None
    contact_force_substep_max: np.ndarray | None = None
    contact_force_filtered_substep_max: np.ndarray | None = None

    @property
    def sample_period_s(self) -> float:
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else float("nan")
