# fltune robot description: the bench of the FL-VB-PSMC paper (Section V, "Experimental setup").
# Plain numbers are SI (m, kg, s, rad, N m, Pa, Hz). Reference of every key: docs/robot-description.md.
# Values from the paper are marked [paper]; everything else is [assumption] with the reason given.

name: paper-al-beam
description: >-
  Single flexible aluminium link, 0.5 m, rectangular section, EC Maxon motor with integrated
  gearbox and incremental encoder, strain gauges 0.05 m from the hub, 1 kHz (FL-VB-PSMC paper, Sec. V).

link:
  length: 0.5                  # [paper] 0.5 m rectangular aluminium beam
  material: aluminium          # [paper] aluminium; built-in E = 70 GPa, rho = 2700 kg/m^3
  section:
    # [assumption] the paper gives no section. 12 mm x 3.2 mm (h = 3.2 mm in the bending plane):
    #   A = 3.84e-5 m^2, I = w h^3/12 = 3.2768e-11 m^4, EI = 2.294 N m^2, rho A L = 0.05184 kg,
    #   mu = M/(rho A L) = 0.02/0.05184 = 0.386 (paper: payload-to-link mass ratio 0.4).
    #   Clamped frequency equation with tip mass (beam-reference.md):
    #   1 + cos l cosh l + mu l (cos l sinh l - sin l cosh l) = 0  ->  lambda_1 = 1.4807,
    #   f_1 = lambda_1^2 sqrt(EI/(rho A L^4)) / (2 pi) = 6.56 Hz  (paper footnote 1: 6.5 Hz).
    shape: rectangle
    width: 0.012               # m, in the plane normal to the motion
    thickness: 0.0032          # m, depth h in the bending plane; gauge surface at h/2
  damping_ratio: [0.01, 0.005] # [assumption] bare aluminium strip: ~1 % first mode, 0.5 % higher
                               # (a list is per mode; the last value repeats for higher modes)

payload:
  mass: 0.02                   # [paper] 0.02 kg at the free end
  inertia: 1.0e-7              # [assumption] kg m^2 about the attachment point: a compact 20 g
                               # block, ~ M (s^2)/6 with s = 5.5 mm
  mass_range: [0.0, 0.05]      # [assumption] payloads the design must tolerate (kg)

joint:                         # EC Maxon motor + integrated gearbox + incremental encoder [paper];
                               # the figures are [assumptions] for a plausible catalogue combination
  hub_inertia: 2.0e-4          # kg m^2: clamp block and shaft adapter on the output side
  rotor_inertia: 1.81e-5       # kg m^2 motor side: EC 45 flat class rotor (181 g cm^2)
  gear_ratio: 74               # planetary gearhead 74:1 (reflected rotor 1.81e-5*74^2 = 0.099 kg m^2)
  peak_torque: 12.0            # N m joint side: above T = 7.9 N m + gravity torque 0.23 N m
  max_speed: 8.0               # rad/s joint side (~5650 rpm at the motor), above V = 3 rad/s
  viscous_friction: 0.05       # N m s/rad joint side (gearhead losses, to be identified)
  coulomb_friction: 0.1        # N m joint side (to be identified from a motor log)
  encoder_counts: 4096         # counts per motor revolution (1024-line encoder, quadrature x4);
                               # joint resolution 2 pi/(4096*74) = 2.07e-5 rad
  torque_constant: 0.0335      # N m/A motor side, EC 45 flat 24 V class (for current logs)
  range: [-1.5707963267948966, 1.5707963267948966]  # rad: from straight down to straight up
                               # (now enforced by end stops in the simulator, issue 12)
  # bench effects (issue 12), all [assumption]s until identified on the bench:
  current_loop_bandwidth_hz: 1000  # Hz: current loop of a small servo drive (ESCON/EPOS class
                               # datasheets quote 0.5-2 kHz)
  static_friction: 0.15        # N m joint side: breakaway 1.5x the Coulomb level, typical of a
                               # greased planetary head (to be identified with a slow torque ramp)
  stribeck_velocity: 0.05      # rad/s joint side (~35 rpm at the motor): Stribeck hump width
  end_stop_stiffness: 1.0e4    # N m/rad: elastomer bumper at the output flange (fltune default)
  end_stop_damping: 20.0       # N m s/rad: zeta ~0.3 on the 0.109 kg m^2 joint axis
                               # (2*0.3*sqrt(1e4*0.109) = 19.8), restitution ~0.37
  # max_speed above is the no-load speed of the torque-speed envelope (no supply_voltage and
  # resistance given): motoring torque falls from peak_torque at rest to 0 at 8 rad/s

strain_gauge:
  position: 0.05               # [paper] x_s = 0.05 m from the motor hub
  gauge_factor: 2.0            # [assumption] constantan foil gauge
  bridge: half                 # [paper] "a pair of strain gauges" -> half bridge (two active arms)

gravity: 9.81                  # m/s^2; [paper] the link moves in the vertical plane (Fig. 1)
boundary: clamped              # modes of the link clamped at the hub (the paper's eq. 1-2 basis)

controller:
  sample_rate: 1000            # [paper] Hz, TwinCAT at 1 kHz
  torque_limit: 7.9            # [paper] F (the paper's T), N m
  velocity_limit: 3.0          # [paper] V, rad/s
  time_constant: 0.1           # [paper] H, s
  pid: {kp: 150, ki: 15, kd: 6.5}   # [paper] N m/rad, N m/(rad s), N m s/rad
  strain_gain: 3500            # [paper] K_s, (rad/s) per unit strain (root-locus choice)
  delay_samples: 1             # [assumption] one sample of computation delay, as on a real 1 kHz
                               # TwinCAT loop (read encoder, compute, write torque next cycle)

requirements:                  # free mapping, read by design/verify (the full list: docs/verify.md)
  tip_error_m: 0.002           # steady-state end-effector error after a step, m
  human_band_hz: 2.3           # first closed-loop mode must stay above this band, Hz
  load_cell_bandwidth_hz: 30.0 # [assumption] load cell + DAQ low-pass for the collision force (the paper's Beckhoff chain is not specified; bench DAQs filter at 10-100 Hz)
  claim_margin: 0.10           # [assumption] a "lower than" paper claim reappears at >= 10 % lower
  # Verify's other requirements keep their documented defaults (docs/verify.md), among them:
  # max_joint_speed_rad_s: 3.0       # default: controller.velocity_limit [paper V]; every checked joint
  #                                  # speed <= this (1 + velocity_tolerance), whatever V a params file holds
  # min_damping_ratio_relative: 0.5  # [assumption] pole damping / the plant's own smallest structural
  #                                  # damping, every robustness sample
  # Requirements hold over payload.mass_range and the other tolerances by default; to check one at the
  # nominal point only, mark it, e.g.  tip_error_m: {value: 0.002, nominal_only: true}

uncertainty:                   # issue 12: what verify's robustness and --sensitivity vary (the fltune
                               # defaults, written out; docs/robot-description.md "uncertainty")
  joint.rotor_inertia: {factor: [0.7, 1.3]}   # [assumption] catalogue rotor inertia and the gearhead's
                               # own inertia reflected at 74^2: +-30 % (issue 12: the figure that decides
                               # the joint-speed overshoot)
  payload.mass: {range: [0.0, 0.05]}          # = payload.mass_range [assumption]
  link.youngs_modulus: {factor: [0.95, 1.05]} # [assumption] aluminium alloy handbook spread +-5 %
  link.damping_ratio: {factor: [0.5, 2.0], distribution: log-uniform}  # [assumption] structural
                               # damping is known to a factor of 2 until a ring-down is identified
  joint.viscous_friction: {factor: [0.5, 1.5]}  # [assumption] until identified from a motor log
  joint.coulomb_friction: {factor: [0.5, 1.5]}  # [assumption] idem
  joint.static_friction: {factor: [0.5, 1.5]}   # [assumption] idem (slow torque ramp)
  controller.delay_samples: {range: [0, 2]}     # [assumption] 0-2 samples of computation delay
  strain_gauge.gauge_factor: {factor: [0.95, 1.05]}  # [assumption] gauge-chain scale error: gauge
                               # factor tolerance, bridge completion and amplifier gain, +-5 % in all
