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
  # Rigid inertia J = 0.0470 kg m^2 (hub 0.004 + profile rho A L^3/3 = 0.0185 + payload M L^2 = 0.0245),
  # gravity 0, F = 2 N m: the torque can decelerate the arm at F/J = 42.5 rad/s^2.
  sample_rate: 1000
  torque_limit: 2.0
  velocity_limit: .inf         # V = inf: no velocity bound in the proxy (classic PSMC, eq. 6 off)
  time_constant: 0.3
    # H. Without V the proxy returns along the sliding manifold at e/H, and the joint must follow it
    # with deceleration e/H^2 <= F/J: overdamped recovery holds for errors e <= F H^2/J = 3.8 rad
    # (the large push of `fltune verify` reaches 3.0 rad, the collision 0.84 rad). H = 0.05 s
    # covered only 0.1 rad: the arm overshot by 2.0 rad after the push and 0.36 rad after the
    # collision, passing the joint range by 62 deg. `fltune design` still warns, because it sizes the
    # budget for errors up to the whole joint range (6 rad: H >= 0.376 s); H = 0.4 s would meet that
    # but the free-motion tip error 1.5 s after a move then misses the 2 mm requirement (3.4 mm; at
    # H = 0.3 s: 1.2 mm). A finite V (V J/F <= H) is the other way to bound the deceleration.
  pid: {kp: 20, ki: 0, kd: 1.6}
    # kp: joint natural frequency sqrt(kp/J) = 3.3 Hz; a saturated coupling lags the proxy by F/kp
    #   = 0.1 rad. kd: coupling damping ratio kd/(2 sqrt(kp J)) = 0.83 (kd = 0.8 gave 0.41, a 35 %
    #   overshoot of every proxy velocity change); the derivative of one encoder count is
    #   kd/T * 2 pi/65536 = 0.15 N m = 8 % of F. ki = 0: no gravity, and 0.01 N m Coulomb friction
    #   leaves at most 0.5 mrad (0.35 mm at the tip). With this kd the hub damper couples the link's
    #   first mode to the joint: design finds it at 3.8 Hz with damping 0.39 (K_s = 0 needed) and
    #   warns that 3.3 Hz is not a factor 2 below it; the linear checks pass.
  # strain_gain left out: the joint loop already damps the first mode, design proposes K_s = 0 (the
  # earlier 800 had the sign that removes damping with fltune's strain convention).
