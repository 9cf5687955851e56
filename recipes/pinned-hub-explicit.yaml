# fltune robot description: a direct-drive arm with a custom extruded profile, modes computed
# with the hub free to rotate (boundary: pinned-hub, the hub inertia enters the modes).
# Shows: explicit section (area, second moment, gauge distance from a profile datasheet),
# explicit youngs_modulus + density without a material, pinned-hub boundary, gear_ratio 1.
# Plain numbers are SI. Reference of every key: docs/robot-description.md.

name: pinned-hub-explicit
description: 0.7 m extruded aluminium profile on a direct-drive motor, horizontal plane.

link:
  length: 0.7
  youngs_modulus: 69.0e9       # Pa, from the profile datasheet (no built-in material)
  density: 2700.0              # kg/m^3
  section:
    shape: explicit            # could be left out: the keys make the shape unambiguous
    area: 6.0e-5               # m^2
    second_moment: 1.2e-10     # m^4 about the bending axis
    outer_fiber: 0.0025        # m, neutral axis to the gauge surface
    # EI = 8.28 N m^2, rho A L = 0.1134 kg, mu = 0.441, J/(rho A L^3) = 3.6e-5: clamped with tip
    # mass and rotary inertia (beam-reference.md) lambda_1 = 1.44976 -> f_1 = 4.88 Hz. With the
    # hub free (pinned-hub, hub inertia 0.004 kg m^2) the lowest flexible frequency is higher
    # (fltune identify: 15.0 Hz pinned-hub vs 4.88 Hz clamped).
  damping_ratio: 0.008

payload:
  mass: 0.05
  inertia: 2.0e-6

joint:
  hub_inertia: 0.004           # kg m^2 (direct-drive rotor and clamp: enters the pinned-hub modes)
  rotor_inertia: 0.0           # included in hub_inertia for a direct drive
  gear_ratio: 1
  peak_torque: .inf            # unknown: no clamp beyond the controller's torque limit
  max_speed: .inf
  viscous_friction: 0.002
  coulomb_friction: 0.01
  encoder_counts: 65536
  torque_constant: 0.25
  range: [-3.0, 3.0]

strain_gauge:
  position: 0.04
  gauge_factor: 2.0
  bridge: half

gravity: 0.0
boundary: pinned-hub

controller:
  sample_rate: 1000
  torque_limit: 2.0
  velocity_limit: .inf         # V = inf: no velocity bound in the proxy
  time_constant: 0.05
  pid: {kp: 20, ki: 0, kd: 0.8}
  strain_gain: 800
