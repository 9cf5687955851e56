# fltune sweep file: which link thicknesses and payloads pass verify on the paper's bench (at V = 3 and 2.5)?
# Run:  fltune sweep recipes/sweep-paper-section.yaml -o sweep-paper-section.csv --workers 2
# Reference of every key: docs/sweep.md. The base robot is the paper bench (recipes/paper-al-beam.yaml);
# each point replaces the named robot-file values and goes through identify -> design -> verify.

name: paper-section-sweep
robot: paper-al-beam.yaml          # relative to this file (else to the working directory)
stage: verify                      # identify | design | verify

axes:                              # grid: the product of the axes (last one varies fastest)
  link.section.thickness: [0.003, 0.0032, 0.0035, 0.004]   # m; [assumption] catalogue strip
                                   # thicknesses around the recipe's assumed 3.2 mm (the paper gives none)
  payload.mass: [0.0, 0.02, 0.05]  # kg; [paper] 0.02 kg, and the ends of the recipe's
                                   # [assumption] payload.mass_range [0, 0.05]
  controller.velocity_limit: [3.0, 2.5]  # rad/s; [paper] V = 3, and 2.5 just below what fltune design
                                   # reports as checks.velocity_limit_for_joint_bound_rad_s (2.56 on the bench)

modes: 3                           # flexible modes per point's model (fltune identify --modes)
timeout_s: 1800                    # s, wall-time limit per point (--timeout wins); [assumption] a point of
                                   # this sweep took ~80 s on a shared 2-core machine before the speed work
                                   # of Dec 2026 (24 points in 3 min 24 s on 2 workers after it, ~17 s each):
                                   # 1800 s is >20x either, so only a hung point reaches it (it becomes a
                                   # failed row; --resume reruns it)

verify:                            # fltune verify options for every point
  monte_carlo: 16                  # Monte Carlo samples in the robustness scenario (tune's default)
  seed: 0                          # the same samples for every point (common random numbers)
  time_scale: 1.0                  # full-length scenarios

plot:
  axes: [link.section.thickness, payload.mass]
  metric: damping_ratio            # closed-loop zeta1 of the design, per point
