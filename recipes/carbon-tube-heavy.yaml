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
  supply_voltage: 48           # V [assumption] 48 V servo supply: with torque_constant and
  resistance: 0.6              # ohm [assumption] terminal resistance of a 200 W brushless motor,
                               # the envelope's no-load speed is 48/(0.07*100) = 6.9 rad/s and the
                               # voltage-limited stall torque 100*0.07*48/0.6 = 560 N m (the current
                               # limit, peak_torque, binds first)

strain_gauge:
  position: 0.1                # m from the hub
  signal:                      # what the firmware reads (docs/robot-description.md, strain_gauge.signal)
    unit: counts               # [assumption] a 16-bit ADC behind a bridge amplifier
    bridge: full               # four active arms (bending, temperature-compensated)
    gauge_factor: 2.1          # [assumption] constantan foil gauge
    excitation_v: 5.0          # [assumption] V, bridge excitation
    amplifier_gain: 200        # [assumption] V/V, instrumentation amplifier
    adc_bits: 16               # [assumption] ADC resolution
    adc_range_v: 10.0          # [assumption] V, full-scale span (bipolar +-5 V)
    offset: 32768              # [assumption] counts at zero strain: mid-scale of the bipolar ADC
    sign: 1                    # [assumption] tension on the upper face reads positive
    noise_rms: 2.0             # [assumption] counts rms at the ADC (bench-realism helpers)
    noise_density_v_per_sqrt_hz: 1.0e-8   # [assumption] amplifier input noise, V/sqrt(Hz)
    anti_alias_hz: 300         # [assumption] Hz, anti-alias filter before the ADC

gravity: 9.81
boundary: clamped

controller:
  # Rigid inertia J = 1.462 kg m^2 at the nominal 0.5 kg tool (hub 0.004 + rotor 9e-5 * 100^2 = 0.904,
  # tube rho A L^3/3 = 0.057, tool M L^2 + J = 0.5005), gravity torque 5.75 N m (nominal) and
  # 10.65 N m (1 kg). Encoder resolution 2 pi/(16384*100) = 3.8e-6 rad.
  sample_rate: 2000            # Hz
  torque_limit: 25.0           # F, N m: F + 10.65 N m gravity stays inside the 40 N m actuator
  velocity_limit: 3.0          # V, rad/s (joint.max_speed 4 rad/s)
    # V = 3 rather than 2: the 0.5-1 kg tool on the tube rings at 12-19 Hz when the arm stops
    # accelerating at the bound, adding ~0.13 rad/s to the joint speed whatever V is (a/omega_1,
    # a = F/J); at V = 2 that is 6.5 % (verify: 2.14 rad/s after the large push, > 1.05 V), at V = 3
    # it is 4.5 % (3.135 rad/s, limit 3.15). The margin is thin: the tool's first mode is the limit.
  time_constant: 0.3           # H, s: deceleration budget H >= V J/(F - tau_g) = 0.23 s at the
                               # nominal tool (at 1 kg, J = 1.96 kg m^2: 0.41 s, so recoveries from
                               # errors beyond V H = 0.9 rad may overshoot with the heaviest tool;
                               # verify's collision and push run at the nominal one). H = 0.08 s
                               # asked V/H = 25 rad/s^2 of an arm that has 13: the joint overshot the final angle by
                               # 0.157 rad after the collision release. Larger H slows settling
                               # (H = 0.35 s: 5.8 mm tip error 1.5 s after a move, limit 5 mm).
  pid: {kp: 600, ki: 60, kd: 200}
  derivative_filter_hz: 200    # [assumption] first-order low-pass on the PID derivative (firmware
                               # practice): one encoder count through kd/T is 1.5 N m; at 200 Hz the
                               # filter passes the 3.2 Hz joint loop (phase lag 0.9 deg) and cuts
                               # the per-count kick to kd/(T_f + T) * 3.8e-6 = 0.60 N m
    # kp: joint natural frequency sqrt(kp/J) = 3.2 Hz, a factor ~3.8 below the lowest first mode
    #   (~12 Hz at 1 kg); a saturated coupling lags the proxy by F/kp = 0.04 rad << V H = 0.9 rad.
    # kd: coupling damping ratio (kd + b)/(2 sqrt(kp J)) = 3.4, so the rigid joint speed peaks at
    #   1.02 V after a proxy velocity step (checks.joint_speed_peak_ratio_rigid; kd = 25 gave 1.34:
    #   2.47 rad/s at V = 2). Cost: one encoder count through the derivative is kd/T * 3.8e-6 rad
    #   = 1.5 N m = 6 % of F. ki: integral time kp/ki = 10 s, for the gravity-compensation error of
    #   a tool other than the nominal one (up to 4.9 N m over the mass range).
  strain_gain_unit: strain     # [assumption] K_s below is in rad/s per m/m (design also reports it per count)
  strain_gain: 1150            # K_s, (rad/s) per unit strain: design's damping-optimal proposal for
                               # these gains (first mode 0.11 -> 0.28 nominal). Reported and checked
                               # by design, used only with --keep-strain-gain. The sign follows the
                               # strain convention of fltune/robot.py (it depends on the PID: with
                               # kd = 25 the optimum was negative).

requirements:
  tip_error_m: 0.005
