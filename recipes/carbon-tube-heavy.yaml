# fltune robot description: a 1 m carbon-fibre tube carrying a heavy tool (0.5 kg, rotary
# inertia 5e-4 kg m^2 about the attachment point), in the vertical plane, payload varying
# between 0.2 and 1.0 kg. Shows: tube section, a material with a measured modulus that overrides
# the built-in value, payload inertia and mass_range, full bridge. Plain numbers are SI.
# Reference of every key: docs/robot-description.md.

name: carbon-tube-heavy
description: 1 m pultruded CFRP tube, D 25 mm x 1.5 mm wall, 0.5 kg tool, vertical plane.

link:
  length: 1.0
  material: carbon-fibre-ud    # built-in: UD CFRP, E = 130 GPa, rho = 1550 kg/m^3
  youngs_modulus: 120.0e9      # Pa, measured in a 3-point bend test: explicit values override
                               # the material's (density keeps the built-in 1550 kg/m^3)
  section:
    shape: tube
    outer_diameter: 0.025      # m
    wall_thickness: 0.0015     # m (inner diameter 22 mm)
    # A = pi (D^2 - d^2)/4 = 1.1074e-4 m^2, I = pi (D^4 - d^4)/64 = 7.676e-9 m^4,
    # EI = 921.1 N m^2, rho A L = 0.1716 kg. With M = 0.5 kg and J = 5e-4 kg m^2
    # (mu = 2.913, J/(rho A L^3) = 2.91e-3), the clamped frequency equation with tip mass and
    # rotary inertia (beam-reference.md) gives lambda_1 = 0.98744 -> f_1 = 11.37 Hz
    # (M = 0.2 kg: 17.0 Hz; M = 1.0 kg: 8.2 Hz).
  damping_ratio: [0.015, 0.01] # composite tube with bonded end fittings (assumption)

payload:
  mass: 0.5                    # kg
  inertia: 5.0e-4              # kg m^2 about the attachment point at the tip
  mass_range: [0.2, 1.0]       # kg: the tools this arm carries

joint:
  hub_inertia: 4.0e-3          # kg m^2
  rotor_inertia: 9.0e-5        # kg m^2 motor side
  gear_ratio: 100
  peak_torque: 40.0            # N m: gravity torque at M = 1.0 kg is 10.65 N m, F = 25 N m
  max_speed: 4.0               # rad/s joint side
  viscous_friction: 0.3        # N m s/rad
  coulomb_friction: 0.6        # N m
  encoder_counts: 16384        # counts per motor revolution
  torque_constant: 0.07        # N m/A motor side
  range: [-2.0, 2.0]           # rad

strain_gauge:
  position: 0.1                # m from the hub
  gauge_factor: 2.1
  bridge: full                 # four active arms (bending, temperature-compensated)

gravity: 9.81
boundary: clamped

controller:
  sample_rate: 2000            # Hz
  torque_limit: 25.0           # F, N m
  velocity_limit: 2.0          # V, rad/s
  time_constant: 0.08          # H, s
  pid: {kp: 600, ki: 60, kd: 25}
  strain_gain: -2000           # K_s, (rad/s) per unit strain; the sign follows the strain
                               # convention of fltune/robot.py (any sign is accepted)

requirements:
  tip_error_m: 0.005
