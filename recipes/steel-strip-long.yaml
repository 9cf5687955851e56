# fltune robot description: a long, thin spring-steel strip moving in the HORIZONTAL plane,
# no payload. Shows: gravity 0, no payload section, a scalar damping ratio, no PID gains and no
# strain gain (fltune design chooses them), default joint range, quarter bridge, and unit strings
# ("900 mm", "1 kHz"): numeric fields accept a number with a unit; plain numbers are SI.
# KNOWN VERIFY FAILURE (honest, explained in the controller section): with the PID that design's
# rule chooses `fltune verify` fails; with the PID suggested there only the joint-speed checks fail.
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
  backlash_rad: 0.012          # rad total play at the joint [assumption]: catalogue planetary
                               # heads quote 0.5-1 deg no-load backlash (0.7 deg here); the motor
                               # encoder then reads the motor side, theta_m/N
  # range left out: default [-pi, pi] rad

strain_gauge:
  position: 80 mm              # from the hub, past the clamp plate
  # gauge_factor left out: default 2.0
  bridge: quarter

gravity: 0                     # horizontal arm: no gravity torque, no static deflection
# boundary left out: default clamped

controller:
  # Rigid inertia about the joint J = 0.3124 kg m^2 (hub 0.001 + rotor 3.3e-5 * 50^2 = 0.0835, strip
  # rho A L^3/3 = 0.229): the hub is light against the strip. Encoder resolution 2 pi/(2048*50) =
  # 6.1e-5 rad. Figures below: `fltune design` + `fltune verify`, full length.
  sample_rate: 1 kHz
  torque_limit: 6              # F, N m. Deceleration budget on the proxy's manifold V/H = 8 rad/s^2
                               # against F/J = 19.2 (gravity 0): 2.4x headroom. More F only excites
                               # the strip harder (verify, kp 60 kd 25: F = 15 left 3.3x the residual
                               # vibration of F = 6 after the large push, 1.1e-5 vs 3.3e-6).
  velocity_limit: 2.0          # V, rad/s (joint.max_speed 6 rad/s)
  time_constant: 250 ms        # H: >= V J/F = 0.10 s (budget above). The 2 N m collision test asks
                               # V J/2 N m = 0.31 s: with H = 0.15 s the joint overshot its final
                               # angle by 0.134 rad after the release, with 0.25 s by 9 mrad (limit
                               # 17.5 mrad). Not more: the proxy must settle to the 3 mm tip
                               # requirement within 1.5 s of a move, 6 H (H = 0.4 s: 7.1 mm).
  # pid and strain_gain left out: fltune design proposes them. Its PID rule, a triple real pole
  # (s + w_b)^3 on the rigid model with w_b = f1/5 (kp 24.7, ki 42.3, kd 4.73), is too soft for this
  # arm, and verify fails with it (F 6, H 0.25 s, V 2):
  #   - tip error 7.4 mm after settling (requirement 3 mm): the slow integrator tail (kp/ki = 0.58 s)
  #     against 0.15 N m of Coulomb friction; the strip itself bends < 0.05 mm there;
  #   - joint speed 2.46 rad/s in free motion (> 1.05 V; the triple-pole rule peaks at 1.2 V for
  #     any w_b); after the large push 3.0 rad/s: a saturated coupling lags the proxy by F/kp =
  #     0.24 rad and catches up faster than V (not the strip springing back: at F = 15 N m a 100x
  #     stiffer strip still gave 4.6 instead of 4.9 rad/s);
  #   - 2.6e-5 residual strain after the large push (requirement 1.1e-5).
  # What a control engineer would set instead (uncomment; measured: tip error 1.3 mm, overshoots
  # 2.6 mrad collision / 11 mrad push, residual strain 5.1e-6, all passing):
  # pid: {kp: 40, ki: 10, kd: 12}
  #   kp: joint natural frequency sqrt(kp/J) = 1.80 Hz, a factor 2.3 below the 4.07 Hz first mode;
  #     saturated coupling lag F/kp = 0.15 rad < V H = 0.5 rad.
  #   kd: coupling damping ratio (kd + b)/(2 sqrt(kp J)) = 1.72 (rigid joint-speed peak 1.06 V,
  #     checks.joint_speed_peak_ratio_rigid); one encoder count through the derivative is
  #     kd/T * 6.1e-5 rad = 0.73 N m = 12 % of F, the most we would flash.
  #   ki: integral time kp/ki = 4 s: removes the friction offset 0.15 N m/kp = 3.8 mrad without
  #     winding up during a push.
  # Even so the joint-speed checks fail (free motion 2.28, push recovery 2.55, collision approach
  # 2.13 rad/s > 1.05 V = 2.1): the light hub rings against the strip's first mode whenever the
  # proxy's velocity changes, while the proxy stays at V exactly. No coupling we tried bounds the
  # hub speed within 5 %: kd 25 (zeta 2.9) with F = 3 N m gave 2.10 (free motion) / 2.15 (push)
  # rad/s, kd 40 (zeta 4.6) 2.07 / 2.15, and those kd mean 1.5-2.4 N m of derivative noise per
  # encoder count (50-60 % of F). A finer encoder is the hardware fix.

requirements:
  tip_error_m: 0.003
