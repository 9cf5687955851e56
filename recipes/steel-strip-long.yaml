# fltune robot description: a long, thin spring-steel strip moving in the HORIZONTAL plane,
# no payload. Shows: gravity 0, no payload section, a scalar damping ratio, no PID gains and no
# strain gain (fltune design chooses them), default joint range, quarter bridge, and unit strings
# ("900 mm", "1 kHz"): numeric fields accept a number with a unit; plain numbers are SI.
# Reference of every key: docs/robot-description.md.

name: steel-strip-long
description: 0.9 m spring-steel strip, 30 x 4 mm, horizontal plane, no payload, geared servo.

link:
  length: 900 mm
  material: spring-steel       # C75S strip, built-in E = 206 GPa, rho = 7850 kg/m^3
  section:
    shape: rectangle
    width: 30 mm
    thickness: 4 mm            # depth h in the bending (horizontal) plane
    # A = 1.2e-4 m^2, I = 1.6e-10 m^4, EI = 32.96 N m^2, rho A L = 0.848 kg.
    # Clamped-free, 1 + cos l cosh l = 0: lambda_1 = 1.875104, lambda_2 = 4.694091 ->
    # f_1 = 4.09 Hz, f_2 = 25.6 Hz. The first mode sits above the 2.3 Hz band of human motion
    # that the design keeps clear (a 1 m strip would give 3.3 Hz, a 3 mm one 3.1 Hz).
  damping_ratio: 0.003         # scalar: every mode; spring steel rings for a long time

# no payload: section left out (mass 0, inertia 0, no range)

joint:
  hub_inertia: 1.0e-3          # kg m^2: clamp plate of the strip
  rotor_inertia: 3.3e-5        # kg m^2 motor side (brushless servo, assumption)
  gear_ratio: 50
  peak_torque: 20 N m          # joint side (assumption); rigid inertia ~0.23 + 0.08 kg m^2
  max_speed: 6 rad/s
  viscous_friction: 0.08       # N m s/rad joint side
  coulomb_friction: 0.15       # N m joint side
  encoder_counts: 2048         # counts per motor revolution
  # range left out: default [-pi, pi] rad

strain_gauge:
  position: 80 mm              # from the hub, past the clamp plate
  # gauge_factor left out: default 2.0
  bridge: quarter

gravity: 0                     # horizontal arm: no gravity torque, no static deflection
# boundary left out: default clamped

controller:
  sample_rate: 1 kHz
  torque_limit: 15             # F, N m
  velocity_limit: 2.0          # V, rad/s
  time_constant: 150 ms        # H
  # pid and strain_gain left out: fltune design proposes them

requirements:
  tip_error_m: 0.003
