# Every measured figure quoted in the docs, and the test or benchmark that prints it (issue 17).
# Checked by tests/test_docs_figures.py; the rules are in docs/developer-guide.md, "Figures in the docs".
#
# kind computed : recomputed by the default test run (`value`: an expression over the providers of
#                 tests/test_docs_figures.py) and compared at the docs' rounding; `number` picks the
#                 number in `text` when it is not the first one.
# kind simulated: a verify result; tests/benchmarks/bench_docs_figures.py (opt-in) runs `fltune tune`
#                 on the paper recipe (and `fltune verify` on the --pid auto set) and compares the same way.
# kind measured : a time or a rate a benchmark prints (`label`: text the benchmark prints); the row or
#                 sentence is the key, so its values may be re-measured without touching this file.
x-computed: &C tests/test_docs_figures.py::test_computed_figures_match_the_docs
x-simulated: &S tests/benchmarks/bench_docs_figures.py::test_simulated_figures_match_the_docs

figures:
# ------------------------------------------------------------------------------------------- README
- {page: README.md, kind: computed, node: *C, text: "K_s = 699 chosen by design",
   value: 'paper["strain_feedback"]["gain"]'}
- {page: README.md, kind: simulated, node: *S, text: "bounds the proxy exactly (3.000 rad/s)",
   value: 'metrics["scenarios"]["free_motion"]["fl-vb-psmc"]["max_proxy_velocity_rad_s"]'}
- {page: README.md, kind: computed, node: *C, text: "0.109 kg m^2 joint", value: 'model["rigid"]["inertia_kg_m2"]'}
- {page: README.md, kind: simulated, node: *S, text: "reach 3.36 rad/s in free motion",
   value: 'checks["free_motion.fl-vb-psmc.max_joint_velocity_rad_s"]'}
- {page: README.md, kind: simulated, node: *S, text: "V + 5 % = 3.15", number: "3.15",
   value: 'metrics["requirements"]["max_joint_speed_rad_s"]["value"] * 1.05'}
- {page: README.md, kind: computed, node: *C, text: "design predicts 1.17 V",
   value: 'paper["vbpsmc"]["pid_checks"]["velocity_peak_ratio"]'}
- {page: README.md, kind: simulated, node: *S, text: "joint 0.33 deg into its end stop",
   value: 'math.degrees(checks["human_push.fl-vb-psmc.joint_range_exceeded_rad"])'}
- {page: README.md, kind: simulated, node: *S, text: "overshoots by 1.005 deg",
   value: 'math.degrees(checks["collision.fl-vb-psmc.recovery_overshoot_rad"])'}
- {page: README.md, kind: simulated, node: *S, text: "(2.3 deg at the worst corner)",
   value: 'math.degrees(checks["robustness.collision.recovery_overshoot_rad"])'}
- {page: README.md, kind: simulated, node: *S, text: "the slowest pole has 0.00231",
   value: 'checks["robustness.min_damping_ratio"]'}
- {page: README.md, kind: simulated, node: *S, text: "structural damping of about 0.0054",
   value: 'sensitivity("link.damping_ratio")["flips_at"]["robustness.min_damping_ratio"]'}
- {page: README.md, kind: computed, node: *C, text: "stays within 2 mm", value: 'robot.requirements["tip_error_m"] * 1e3'}
- {page: README.md, kind: simulated, node: *S, text: "worst 1.2 mm over 19", value: 'checks["robustness.tip_error_max_m"] * 1e3'}
- {page: README.md, kind: simulated, node: *S, text: "5.7 mm if the runtime is told the nominal payload",
   value: 'metrics["scenarios"]["robustness"]["worst"]["tip_error_max_m_nominal_payload"]["value"] * 1e3'}
- {page: README.md, kind: computed, node: *C, text: "Through a 30 Hz load cell", value: 'robot.requirements["load_cell_bandwidth_hz"]'}
- {page: README.md, kind: simulated, node: *S, text: "contact-force peak is 28 % below", value: 'claim(4)["peak"] * 100'}
- {page: README.md, kind: simulated, node: *S, text: "contact impulse only 3 %", value: 'claim(4)["impulse"] * 100'}
- {page: README.md, kind: computed, node: *C, text: "kd 10.94, whose rigid coupling peaks at 1.016 V", number: "1.016",
   value: 'paper["vbpsmc"]["pid_auto"]["velocity_peak_ratio"]'}
- {page: README.md, kind: computed, node: *C, text: "(`--pid auto`: kp 24, ki 10.77,", number: "10.77",
   value: 'paper["vbpsmc"]["pid_auto"]["ki"]'}
- {page: README.md, kind: computed, node: *C, text: "kd 10.94, whose", value: 'paper["vbpsmc"]["pid_auto"]["kd"]'}
- {page: README.md, kind: measured, node: tests/benchmarks/bench_verify.py::test_bench_verify_and_tune,
   text: "on an idle 2-core machine", label: "fltune tune (default: Monte Carlo 16, 1 job)"}
- {page: README.md, kind: measured, node: tests/benchmarks/bench_before_after.py::test_bench_before_after,
   text: "21 s before this round's speed work", label: "tune stages"}
# ---------------------------------------------------------------------------------------- design.md
- {page: docs/design.md, kind: computed, node: *C, text: "payload 0 kg (GM 0.944 dB",
   value: 'paper["strain_feedback"]["user_gain"]["first_violation"]["payload_mass_kg"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "(GM 0.944 dB", number: "0.944",
   value: 'float(paper["strain_feedback"]["user_gain"]["first_violation"]["detail"].split()[1])'}
- {page: docs/design.md, kind: computed, node: *C, text: "3500 per payload (0 / 0.0125 / 0.02 / 0.025 / 0.0375 / 0.05 kg)",
   number: "0.05", value: 'paper_keep["per_payload"][-1]["payload_mass_kg"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "GM 0.9 / 7.0 / 8.2 / 8.8 / 8.2 / 7.6 dB", number: "7.6",
   value: 'paper_keep["per_payload"][-1]["strain_loop_gm_db"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "GM 0.9 / 7.0 / 8.2 / 8.8 / 8.2 / 7.6 dB", number: "0.9",
   value: 'paper_keep["per_payload"][0]["strain_loop_gm_db"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "PM 2.3 / 25 / 33 / 38 / 38 / 28 deg", number: "28",
   value: 'paper_keep["per_payload"][-1]["strain_loop_pm_deg"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "PM 2.3 / 25 / 33 / 38 / 38 / 28 deg", number: "2.3",
   value: 'paper_keep["per_payload"][0]["strain_loop_pm_deg"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "k1 = 0.205 continuous", value: 'paper["certificates"]["circle"]["sector_lower"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "0.237 discrete", value: 'paper["certificates"]["circle_discrete"]["sector_lower"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "(demand bounds 38.5", value: 'paper["certificates"]["circle"]["torque_demand_bound_nm"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "and 33.3 N m)", value: 'paper["certificates"]["circle_discrete"]["torque_demand_bound_nm"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "overshoot V by 17.3 %",
   value: '(paper["vbpsmc"]["pid_checks"]["velocity_peak_ratio"] - 1) * 100'}
- {page: docs/design.md, kind: computed, node: *C, text: "sqrt(kp/J) = 5.9 Hz", value: 'paper["vbpsmc"]["pid_checks"]["bandwidth_hz"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "against the 4.7 Hz first mode",
   value: '2 * paper["vbpsmc"]["pid_checks"]["bandwidth_limit_hz"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "auto gives kp 24.0", value: 'paper_auto["vbpsmc"]["kp"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "ki 10.8, kd 10.9 (rigid", value: 'paper_auto["vbpsmc"]["ki"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "kd 10.9 (rigid", value: 'paper_auto["vbpsmc"]["kd"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "overshoot 1.6 %, rigid PM 80 deg",
   value: '(paper_auto["vbpsmc"]["pid_checks"]["velocity_peak_ratio"] - 1) * 100'}
- {page: docs/design.md, kind: computed, node: *C, text: "rigid PM 80 deg", value: 'paper_auto["vbpsmc"]["pid_checks"]["pm_deg"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "GM 20 dB;", value: 'paper_auto["vbpsmc"]["pid_checks"]["gm_db"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "full loop PM 74 deg", value: 'paper_auto["margins"]["joint_loop"]["pm_deg"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "GM 17.5 dB; K_s", value: 'paper_auto["margins"]["joint_loop"]["gm_db"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "K_s then 1315", value: 'paper_auto["strain_feedback"]["gain"]'}
- {page: docs/design.md, kind: simulated, node: *S, text: "free motion 3.10 rad/s",
   value: 'auto_checks["free_motion.fl-vb-psmc.max_joint_velocity_rad_s"]'}
- {page: docs/design.md, kind: simulated, node: *S, text: "(limit 3.15)",
   value: 'auto_metrics["requirements"]["max_joint_speed_rad_s"]["value"] * 1.05'}
- {page: docs/design.md, kind: simulated, node: *S, text: "robustness 3.13 rad/s",
   value: 'auto_checks["robustness.max_joint_velocity_rad_s"]'}
- {page: docs/design.md, kind: simulated, node: *S, text: "robust tip error 2.00 mm", value: 'auto_checks["robustness.tip_error_max_m"] * 1e3'}
- {page: docs/design.md, kind: computed, node: *C, text: "(at its 2 mm limit)", value: 'robot.requirements["tip_error_m"] * 1e3'}
- {page: docs/design.md, kind: simulated, node: *S, text: "(0.032 and 0.042 rad against 0.017)",
   value: 'auto_checks["collision.fl-vb-psmc.recovery_overshoot_rad"]'}
- {page: docs/design.md, kind: simulated, node: *S, text: "(0.032 and 0.042 rad against 0.017)",
   value: 'auto_checks["human_push.fl-vb-psmc.recovery_overshoot_rad"]', number: "0.042"}
- {page: docs/design.md, kind: simulated, node: *S, text: "(0.032 and 0.042 rad against 0.017)",
   value: 'auto_metrics["requirements"]["recovery_overshoot_rad"]["value"]', number: "0.017"}
- {page: docs/design.md, kind: simulated, node: *S, text: "speed (3.83 rad/s)",
   value: 'auto_checks["human_push.fl-vb-psmc.max_recovery_velocity_rad_s"]'}
- {page: docs/design.md, kind: simulated, node: *S, text: "9 of 28 independent checks fail",
   value: 'auto_metrics["independent_checks_total"] - auto_metrics["independent_checks_passed"]'}
- {page: docs/design.md, kind: simulated, node: *S, text: "paper's gains: 11 of 28",
   value: 'metrics["independent_checks_total"] - metrics["independent_checks_passed"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "(J = 0.1086 kg m^2", value: 'model["rigid"]["inertia_kg_m2"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "the ratio is 1.17", value: 'paper["checks"]["joint_speed_peak_ratio_rigid"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "(paper recipe: 9 rows,", value: 'len(paper["deflection"]["payload_schedule"]["payload_kg"])'}
- {page: docs/design.md, kind: computed, node: *C, text: "9 rows, 6.3e-7 rad", number: "6.3e-7",
   value: 'paper["deflection"]["payload_schedule"]["max_interpolation_error_rad"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "with the nominal map up to 5.3 mm", number: "5.3",
   value: '1e3 * model["gravity"]["length_m"] * max(abs(a - b) for a, b in zip(paper["deflection"]["payload_schedule"]["offset_rad"][-1], paper["deflection"]["table"]["offset_rad"]))'}
- {page: docs/design.md, kind: computed, node: *C, text: "(at 0.05 kg), with scheduling", value: 'paper["deflection"]["payload_schedule"]["payload_kg"][-1]'}
- {page: docs/design.md, kind: computed, node: *C, text: "band-pass      3.279 - 13.117 Hz", value: 'paper_one["filter"]["low_hz"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "3.279 - 13.117 Hz, centre", number: "13.117", value: 'paper_one["filter"]["high_hz"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "centre 6.558 Hz", value: 'paper_one["filter"]["center_hz"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "K_s            1034.3", value: 'paper_one["strain_feedback"]["gain"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "|K_s| < 297.76", value: 'paper_one["strain_feedback"]["small_gain_bound"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "zeta 0.0414 -> 0.1829", value: 'paper_one["strain_feedback"]["damping_ratio_open"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "0.0414 -> 0.1829 (nominal)", number: "0.1829", value: 'paper_one["strain_feedback"]["damping_ratio"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "the first mode spans 4.7-10.6 Hz", number: "4.7",
   value: 'min(r["first_mode_hz"] for r in paper["per_payload"])'}
- {page: docs/design.md, kind: computed, node: *C, text: "the first mode spans 4.7-10.6 Hz", number: "10.6",
   value: 'max(r["first_mode_hz"] for r in paper["per_payload"])'}
- {page: docs/design.md, kind: computed, node: *C, text: "the band widens to 3.5-14.1 Hz", number: "3.5", value: 'paper["filter"]["low_hz"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "the band widens to 3.5-14.1 Hz", number: "14.1", value: 'paper["filter"]["high_hz"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "binds (K_s = 699)", value: 'paper["strain_feedback"]["gain"]'}
- {page: docs/design.md, kind: measured, node: tests/benchmarks/bench_design.py::test_bench_designed_gain_in_nonlinear_simulation,
   text: "residual strain RMS 0.6-1.6 s is", label: "RMS 0.6-1.6 s"}
- {page: docs/design.md, kind: measured, node: tests/benchmarks/bench_design.py::test_bench_designed_gain_in_nonlinear_simulation,
   text: "lower); the linear design predicts zeta", label: "residual RMS ratio"}
- {page: docs/design.md, kind: measured, node: tests/benchmarks/bench_design.py::test_bench_design_wall_time,
   text: "- Wall time (2-core machine", label: "fltune design paper-al-beam"}
- {page: docs/design.md, kind: measured, node: tests/benchmarks/bench_design.py::test_bench_design_wall_time,
   text: "without the circle LMI)", label: "5-point payload range"}
- {page: docs/design.md, kind: computed, node: *C, text: "nominal alone 971", value: 'paper["strain_feedback"]["optimum_nominal_payload"]["gain"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "(feasible up to 2538", value: 'paper["strain_feedback"]["optimum_nominal_payload"]["feasible_max_gain"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "over 0-0.05 kg 699", number: "699", value: 'paper["strain_feedback"]["gain"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "over 0-0.05 kg 699", number: "0.05", value: 'paper["per_payload"][-1]["payload_mass_kg"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "(feasible up to 708", value: 'paper["strain_feedback"]["feasible_max_gain"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "margins at 0 kg.", value: 'paper["strain_feedback"]["user_gain"]["first_violation"]["payload_mass_kg"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "about 2.5x the small-gain bound", value: 'paper["strain_feedback"]["gain"] / paper["strain_feedback"]["small_gain_bound"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "(699 against 281;", value: 'paper["strain_feedback"]["gain"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "against 281;", value: 'paper["strain_feedback"]["small_gain_bound"]'}
- {page: docs/design.md, kind: computed, node: *C, text: "3.5x with the nominal",
   value: 'paper_one["strain_feedback"]["gain"] / paper_one["strain_feedback"]["small_gain_bound"]'}
# ------------------------------------------------------------------------------ theory-controllers.md
- {page: docs/theory-controllers.md, kind: computed, node: *C, text: "that is 1.5 N m against",
   value: 'recipe("carbon-tube-heavy").controller.pid.kd * 2 * math.pi / (recipe("carbon-tube-heavy").joint.encoder_counts * recipe("carbon-tube-heavy").joint.gear_ratio) * recipe("carbon-tube-heavy").controller.sample_rate_hz'}
- {page: docs/theory-controllers.md, kind: computed, node: *C, text: "against 0.59 N m",
   value: 'recipe("carbon-tube-heavy").controller.pid.kd * 2 * math.pi / (recipe("carbon-tube-heavy").joint.encoder_counts * recipe("carbon-tube-heavy").joint.gear_ratio) / (1 / (2 * math.pi * recipe("carbon-tube-heavy").controller.derivative_filter_hz) + 1 / recipe("carbon-tube-heavy").controller.sample_rate_hz)'}
- {page: docs/theory-controllers.md, kind: computed, node: *C, text: "(a 200 Hz filter at 2 kHz)",
   value: 'recipe("carbon-tube-heavy").controller.derivative_filter_hz'}
- {page: docs/theory-controllers.md, kind: computed, node: *C, text: "filter at 2 kHz)",
   value: 'recipe("carbon-tube-heavy").controller.sample_rate_hz / 1e3'}
# ---------------------------------------------------------------------------- theory-modal-model.md
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "mode 4 (318.7 Hz) is flagged with 5 modes", number: "318.7",
   value: 'identified("paper-al-beam", 5)["modes"][3]["frequency_hz"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "flagged with 5 modes (0.6 %)", number: "0.6",
   value: '100 * identified("paper-al-beam", 5)["modes"][3]["gauge_curvature_ratio"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "seen at 88 %, 58 % and 29 %", number: "88",
   value: '100 * model["modes"][0]["gauge_curvature_ratio"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "seen at 88 %, 58 % and 29 %", number: "58",
   value: '100 * model["modes"][1]["gauge_curvature_ratio"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "seen at 88 %, 58 % and 29 %", number: "29",
   value: '100 * model["modes"][2]["gauge_curvature_ratio"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| f_1..3 clamped | 6.5648, 51.565, 156.009 Hz", number: "6.5648",
   value: 'model["clamped_modes"][0]["frequency_hz"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| f_1..3 clamped | 6.5648, 51.565, 156.009 Hz", number: "51.565",
   value: 'model["clamped_modes"][1]["frequency_hz"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| f_1..3 clamped | 6.5648, 51.565, 156.009 Hz", number: "156.009",
   value: 'model["clamped_modes"][2]["frequency_hz"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "6.8592, 51.608, 156.024 Hz |", number: "6.8592",
   value: 'model["clamped_modes"][0]["pinned_hub_frequency_hz"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "6.8592, 51.608, 156.024 Hz |", number: "51.608",
   value: 'model["clamped_modes"][1]["pinned_hub_frequency_hz"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "6.8592, 51.608, 156.024 Hz |", number: "156.024",
   value: 'model["clamped_modes"][2]["pinned_hub_frequency_hz"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "(J_h = 0.0993 kg m^2)",
   value: 'model["rigid"]["hub_inertia_kg_m2"] + model["rigid"]["reflected_rotor_inertia_kg_m2"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| lambda_1..3 (clamped) | 1.480667, 4.149754, 7.218072", number: "1.480667",
   value: 'model["clamped_modes"][0]["lam"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| lambda_1..3 (clamped) | 1.480667, 4.149754, 7.218072", number: "7.218072",
   value: 'model["clamped_modes"][2]["lam"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| participation_1, k_stat_1 | 0.09553 sqrt(kg) m, 0.2206 sqrt(kg)",
   number: "0.09553", value: 'model["modes"][0]["participation"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| participation_1, k_stat_1 | 0.09553 sqrt(kg) m, 0.2206 sqrt(kg)",
   number: "0.2206", value: 'model["modes"][0]["gravity_load_factor"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| strain_1, k_dyn,1 | 0.1003 1/(sqrt(kg) m), -9.58e-3 strain/rad",
   number: "0.1003", value: 'model["modes"][0]["strain_per_modal_coordinate"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| strain_1, k_dyn,1 | 0.1003 1/(sqrt(kg) m), -9.58e-3 strain/rad",
   number: "-9.58e-3", value: 'model["modes"][0]["k_dyn"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| rigid inertia | 0.10864 kg m^2", value: 'model["rigid"]["inertia_kg_m2"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| gravity torque c | 0.22524 N m |", value: 'model["rigid"]["gravity_torque_nm"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| w_L(0), w'_L(0) | -7.028 mm", number: "-7.028", value: '1e3 * model["gravity"]["tip_deflection_m"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "-7.028 mm, -0.01993 rad |", number: "-0.01993", value: 'model["gravity"]["tip_slope_rad"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| static gauge strain | -133.4 microstrain |", value: '1e6 * model["gravity"]["static_strain_at_gauge"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| 0.014054 rad, 0.014056 rad, 9.96e-5 rad", number: "0.014054", value: 'model["gravity"]["joint_offset_rad"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| 0.014054 rad, 0.014056 rad, 9.96e-5 rad", number: "0.014056", value: 'model["gravity"]["coefficient_rad"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "| 0.014054 rad, 0.014056 rad, 9.96e-5 rad", number: "9.96e-5", value: 'model["gravity"]["first_order_max_error_rad"]'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "12 x 3.2 mm aluminium", number: "12", value: '1e3 * robot.link.section.width_m'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "12 x 3.2 mm aluminium", number: "3.2", value: '1e3 * robot.link.section.thickness_m'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "tip within 2e-5 with 3", number: "2e-5",
   value: '(d := identified("paper-al-beam", 3)["gravity"]) and abs(d["modal_tip_deflection_m"] / d["tip_deflection_m"] - 1)'}
- {page: docs/theory-modal-model.md, kind: computed, node: *C, text: "converges more slowly, 0.2 % with 4 modes", number: "0.2",
   value: '(d := identified("paper-al-beam", 4)) and 100 * abs(sum(e * m["strain_per_modal_coordinate"] for e, m in zip(d["gravity"]["modal_coordinates"], d["modes"])) / d["gravity"]["static_strain_at_gauge"] - 1)'}
# -------------------------------------------------------------------------------------- contracts.md
- {page: docs/contracts.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "s per sample on one core at 1 kHz, ", label: "samples/s"}
- {page: docs/contracts.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "samples/s on an idle machine", label: "samples/s"}
- {page: docs/contracts.md, kind: computed, node: *C, text: "(`first flexible mode 4.66 Hz at", number: "4.66",
   value: 'min(r["first_mode_hz"] for r in paper["per_payload"])'}
- {page: docs/contracts.md, kind: computed, node: *C, text: "payload 0.05 kg`)",
   value: 'min(paper["per_payload"], key=lambda r: r["first_mode_hz"])["payload_mass_kg"]'}
# ----------------------------------------------------------------------------------------- sweep.md
- {page: docs/sweep.md, kind: computed, node: *C, text: "K_s = 699, 11 failed checks, the same row", value: 'paper["strain_feedback"]["gain"]'}
- {page: docs/sweep.md, kind: simulated, node: *S, text: "K_s = 699, 11 failed checks, the same row", number: "11",
   value: 'metrics["independent_checks_total"] - metrics["independent_checks_passed"] + metrics["restated_checks_total"] - metrics["restated_checks_passed"]'}
- {page: docs/sweep.md, kind: computed, node: *C, text: "(1.17 on the", value: 'paper["checks"]["joint_speed_peak_ratio_rigid"]'}
# ---------------------------------------------------------------------------------------- verify.md
- {page: docs/verify.md, kind: simulated, node: *S, text: "obstacle) [0.46 s]",
   value: 'metrics["scenario_definitions"]["collision"]["impact_transient_s"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "[76 ms]", value: '1e3 * metrics["scenario_definitions"]["collision"]["springback_s"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "5.71 mm, already far beyond",
   value: '1e3 * metrics["scenarios"]["robustness"]["worst"]["tip_error_max_m_nominal_payload"]["value"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "has margin -0.094 rad/s at",
   value: 'sensitivity("joint.rotor_inertia")["checks"]["robustness.max_joint_velocity_rad_s"][0]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "falling steadily to -0.290 rad/s at 1.3 x", number: "-0.290",
   value: 'sensitivity("joint.rotor_inertia")["checks"]["robustness.max_joint_velocity_rad_s"][-1]'}
- {page: docs/verify.md, kind: computed, node: *C, text: "(rigid joint inertia 0.079 to",
   value: 'model["rigid"]["inertia_kg_m2"] - 0.3 * model["rigid"]["reflected_rotor_inertia_kg_m2"]'}
- {page: docs/verify.md, kind: computed, node: *C, text: "0.138 kg m^2), the widest",
   value: 'model["rigid"]["inertia_kg_m2"] + 0.3 * model["rigid"]["reflected_rotor_inertia_kg_m2"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "(payload: 0.11 rad/s",
   value: 'max(sensitivity("payload.mass")["checks"]["robustness.max_joint_velocity_rad_s"]) - min(sensitivity("payload.mass")["checks"]["robustness.max_joint_velocity_rad_s"])'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "delay: 0.024 rad/s",
   value: 'max(sensitivity("controller.delay_samples")["checks"]["robustness.max_joint_velocity_rad_s"]) - min(sensitivity("controller.delay_samples")["checks"]["robustness.max_joint_velocity_rad_s"])'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "structural damping of about 0.0054 (mode 1)",
   value: 'sensitivity("link.damping_ratio")["flips_at"]["robustness.min_damping_ratio"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "recipe 90 N for FL-VB-PSMC",
   value: 'metrics["scenarios"]["collision"]["fl-vb-psmc"]["sampled_peak_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "226 N for the high-V run",
   value: 'metrics["scenarios"]["collision"]["fl-vb-psmc-high-v"]["sampled_peak_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "load-cell peaks are both 8.8 N",
   value: 'metrics["scenarios"]["collision"]["fl-vb-psmc"]["peak_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "load-cell peaks are both 8.8 N",
   value: 'metrics["scenarios"]["collision"]["fl-vb-psmc-high-v"]["peak_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "(240 N at",
   value: 'metrics["scenarios"]["collision"]["pd-sat"]["raw_peak_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "(18 µε on the paper recipe)",
   value: '1e6 * metrics["requirements"]["residual_vibration_strain"]["value"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "(0.0025 on the paper recipe)", value: 'metrics["requirements"]["min_damping_ratio"]["value"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "(0.02 on the paper recipe)", value: 'metrics["requirements"]["first_mode_damping_ratio"]["value"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "FAILED (11 of 28 independent checks failed; 6 design constraints re-checked, all hold)",
   value: 'metrics["independent_checks_total"] - metrics["independent_checks_passed"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "FAILED (11 of 28 independent checks failed; 6 design constraints re-checked, all hold)",
   number: "28", value: 'metrics["independent_checks_total"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "FAILED (11 of 28 independent checks failed; 6 design constraints re-checked, all hold)",
   number: "6", value: 'metrics["restated_checks_total"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "tip error over the 19 corners", value: 'metrics["scenarios"]["robustness"]["n_corners"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "and 16 Monte Carlo samples is 1.23 mm", value: 'metrics["scenarios"]["robustness"]["monte_carlo"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "and 16 Monte Carlo samples is 1.23 mm", number: "1.23",
   value: '1e3 * checks["robustness.tip_error_max_m"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "reaches 5.71 mm (4.31 mm at the empty",
   value: '1e3 * metrics["scenarios"]["robustness"]["worst"]["tip_error_max_m_nominal_payload"]["value"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "reaches 5.71 mm (4.31 mm at the empty", number: "4.31",
   value: '1e3 * corner("payload.mass=min")["tip_error_max_m_nominal_payload"]'}
- {page: docs/verify.md, kind: computed, node: *C, text: "= 12.4 - 7.0 = 5.3 mm", number: "12.4",
   value: '-1e3 * build(robot.with_payload_mass(0.05))["gravity"]["tip_deflection_m"]'}
- {page: docs/verify.md, kind: computed, node: *C, text: "= 12.4 - 7.0 = 5.3 mm", number: "7.0", value: '-1e3 * model["gravity"]["tip_deflection_m"]'}
- {page: docs/verify.md, kind: computed, node: *C, text: "= 12.4 - 7.0 = 5.3 mm", number: "5.3",
   value: '1e3 * (abs(build(robot.with_payload_mass(0.05))["gravity"]["tip_deflection_m"]) - abs(model["gravity"]["tip_deflection_m"]))'}
- {page: docs/verify.md, kind: computed, node: *C, text: "(x cos 22.5 deg = 4.9 mm", number: "4.9",
   value: '1e3 * (abs(build(robot.with_payload_mass(0.05))["gravity"]["tip_deflection_m"]) - abs(model["gravity"]["tip_deflection_m"])) * math.cos(math.radians(22.5))'}
# verify.md, Outcome on the paper recipe
- {page: docs/verify.md, kind: computed, node: *C, text: "K_s = 699 chosen by the", value: 'paper["strain_feedback"]["gain"]'}
- {page: docs/verify.md, kind: computed, node: *C, text: "band 3.52-14.1 Hz", number: "3.52", value: 'paper["filter"]["low_hz"]'}
- {page: docs/verify.md, kind: computed, node: *C, text: "band 3.52-14.1 Hz", number: "14.1", value: 'paper["filter"]["high_hz"]'}
- {page: docs/verify.md, kind: computed, node: *C, text: "mode damping 0.041 -> 0.184", number: "0.041", value: 'paper["strain_feedback"]["damping_ratio_open"]'}
- {page: docs/verify.md, kind: computed, node: *C, text: "mode damping 0.041 -> 0.184", number: "0.184", value: 'paper["strain_feedback"]["damping_ratio"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "joint 3.36 rad/s, proxy 3.000 rad/s",
   value: 'checks["free_motion.fl-vb-psmc.max_joint_velocity_rad_s"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "joint 3.36 rad/s, proxy 3.000 rad/s", number: "3.000",
   value: 'metrics["scenarios"]["free_motion"]["fl-vb-psmc"]["max_proxy_velocity_rad_s"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "0.22 mm; 7.10 mm without (static 7.02 mm",
   value: '1e3 * metrics["scenarios"]["free_motion"]["fl-vb-psmc"]["tip_error_max_m"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "0.22 mm; 7.10 mm without (static 7.02 mm", number: "7.10",
   value: '1e3 * metrics["scenarios"]["free_motion"]["vb-psmc-no-deflection"]["tip_error_max_m"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "0.22 mm; 7.10 mm without (static 7.02 mm", number: "7.02",
   value: '1e3 * metrics["scenarios"]["free_motion"]["vb-psmc-no-deflection"]["tip_error_static_m"]'}
- {page: docs/verify.md, kind: computed, node: *C, text: "`|w(L)|` is 7.03 mm", value: '-1e3 * model["gravity"]["tip_deflection_m"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "residual 3.7 µε vs 116 µε",
   value: '1e6 * metrics["scenarios"]["free_motion"]["fl-vb-psmc"]["residual_vibration_strain"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "residual 3.7 µε vs 116 µε", number: "116",
   value: '1e6 * metrics["scenarios"]["free_motion"]["vb-psmc"]["residual_vibration_strain"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "before the contact 3.17 vs 4.77 (PSMC), 4.78 (PD-sat) rad/s",
   value: 'claim(3)["fl-vb-psmc"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "before the contact 3.17 vs 4.77 (PSMC), 4.78 (PD-sat) rad/s", number: "4.77",
   value: 'claim(3)["psmc"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "before the contact 3.17 vs 4.77 (PSMC), 4.78 (PD-sat) rad/s", number: "4.78",
   value: 'claim(3)["pd-sat"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "no (V + 5.7 %)",
   value: '100 * (claim(3)["fl-vb-psmc"] / metrics["requirements"]["max_joint_speed_rad_s"]["value"] - 1)'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "load-cell peak 8.83 vs 12.20 N (28 % lower); impulse 10.93 vs 11.29 N s (3 % lower); quasi-static 3.97 vs 3.98 N",
   number: "8.83", value: 'metrics["scenarios"]["collision"]["fl-vb-psmc"]["peak_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "load-cell peak 8.83 vs 12.20 N (28 % lower); impulse 10.93 vs 11.29 N s (3 % lower); quasi-static 3.97 vs 3.98 N",
   number: "12.20", value: 'metrics["scenarios"]["collision"]["pd-sat"]["peak_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "load-cell peak 8.83 vs 12.20 N (28 % lower); impulse 10.93 vs 11.29 N s (3 % lower); quasi-static 3.97 vs 3.98 N",
   number: "28", value: '100 * claim(4)["peak"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "load-cell peak 8.83 vs 12.20 N (28 % lower); impulse 10.93 vs 11.29 N s (3 % lower); quasi-static 3.97 vs 3.98 N",
   number: "10.93", value: 'metrics["scenarios"]["collision"]["fl-vb-psmc"]["contact_impulse_n_s"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "load-cell peak 8.83 vs 12.20 N (28 % lower); impulse 10.93 vs 11.29 N s (3 % lower); quasi-static 3.97 vs 3.98 N",
   number: "11.29", value: 'metrics["scenarios"]["collision"]["pd-sat"]["contact_impulse_n_s"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "load-cell peak 8.83 vs 12.20 N (28 % lower); impulse 10.93 vs 11.29 N s (3 % lower); quasi-static 3.97 vs 3.98 N",
   number: "3", value: '100 * claim(4)["impulse"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "load-cell peak 8.83 vs 12.20 N (28 % lower); impulse 10.93 vs 11.29 N s (3 % lower); quasi-static 3.97 vs 3.98 N",
   number: "3.97", value: 'metrics["scenarios"]["collision"]["fl-vb-psmc"]["quasi_static_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "load-cell peak 8.83 vs 12.20 N (28 % lower); impulse 10.93 vs 11.29 N s (3 % lower); quasi-static 3.97 vs 3.98 N",
   number: "3.98", value: 'metrics["scenarios"]["collision"]["pd-sat"]["quasi_static_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "static strain 1370 vs 1397 / 1372 µε (1.9 % / 0.2 %)",
   value: '1e6 * metrics["scenarios"]["collision"]["fl-vb-psmc"]["contact_strain_static"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "static strain 1370 vs 1397 / 1372 µε (1.9 % / 0.2 %)", number: "1397",
   value: '1e6 * metrics["scenarios"]["collision"]["psmc"]["contact_strain_static"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "static strain 1370 vs 1397 / 1372 µε (1.9 % / 0.2 %)", number: "1372",
   value: '1e6 * metrics["scenarios"]["collision"]["pd-sat"]["contact_strain_static"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "static strain 1370 vs 1397 / 1372 µε (1.9 % / 0.2 %)", number: "1.9",
   value: '100 * claim(5)["vs_psmc"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "static strain 1370 vs 1397 / 1372 µε (1.9 % / 0.2 %)", number: "0.2",
   value: '100 * claim(5)["vs_pd_sat"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "static strain 1370 vs 1387 µε (1.2 %)",
   value: '1e6 * metrics["scenarios"]["collision"]["fl-vb-psmc"]["contact_strain_static"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "static strain 1370 vs 1387 µε (1.2 %)", number: "1387",
   value: '1e6 * metrics["scenarios"]["collision"]["fl-vb-psmc-high-v"]["contact_strain_static"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "static strain 1370 vs 1387 µε (1.2 %)", number: "1.2", value: '100 * claim(6)'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "PSMC 0.17 deg / 0 crossings; FL 1.005 deg / 1; PD-sat 4.42 deg / 1",
   value: 'math.degrees(claim(7)["psmc"])'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "PSMC 0.17 deg / 0 crossings; FL 1.005 deg / 1; PD-sat 4.42 deg / 1", number: "1.005",
   value: 'math.degrees(claim(7)["fl-vb-psmc"])'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "PSMC 0.17 deg / 0 crossings; FL 1.005 deg / 1; PD-sat 4.42 deg / 1", number: "4.42",
   value: 'math.degrees(claim(7)["pd-sat"])'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "displaced 153 deg, back at -V, 0.05 deg overshoot, 8.1 µε; PD-sat swings back at 7.99 rad/s, 4.8 deg overshoot",
   value: 'math.degrees(metrics["scenarios"]["human_push"]["fl-vb-psmc"]["max_displacement_rad"])'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "displaced 153 deg, back at -V, 0.05 deg overshoot, 8.1 µε; PD-sat swings back at 7.99 rad/s, 4.8 deg overshoot",
   number: "0.05", value: 'math.degrees(checks["human_push.fl-vb-psmc.recovery_overshoot_rad"])'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "displaced 153 deg, back at -V, 0.05 deg overshoot, 8.1 µε; PD-sat swings back at 7.99 rad/s, 4.8 deg overshoot",
   number: "8.1", value: '1e6 * checks["human_push.fl-vb-psmc.residual_vibration_strain"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "displaced 153 deg, back at -V, 0.05 deg overshoot, 8.1 µε; PD-sat swings back at 7.99 rad/s, 4.8 deg overshoot",
   number: "7.99", value: 'metrics["scenarios"]["human_push"]["pd-sat"]["max_recovery_velocity_rad_s"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "displaced 153 deg, back at -V, 0.05 deg overshoot, 8.1 µε; PD-sat swings back at 7.99 rad/s, 4.8 deg overshoot",
   number: "4.8", value: 'math.degrees(metrics["scenarios"]["human_push"]["pd-sat"]["recovery_overshoot_rad"])'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "the same, 3.35 rad/s, without strain feedback",
   value: 'metrics["scenarios"]["free_motion"]["vb-psmc"]["max_joint_velocity_rad_s"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "the large-push recovery peaks at 3.78 rad/s",
   value: 'checks["human_push.fl-vb-psmc.max_recovery_velocity_rad_s"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "= 4 N (3.97-4.06 N over the four", number: "3.97",
   value: 'min(metrics["scenarios"]["collision"]["fl-vb-psmc"]["quasi_static_contact_force_n"], metrics["scenarios"]["collision"]["fl-vb-psmc-high-v"]["quasi_static_contact_force_n"], metrics["scenarios"]["collision"]["psmc"]["quasi_static_contact_force_n"], metrics["scenarios"]["collision"]["pd-sat"]["quasi_static_contact_force_n"])'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "= 4 N (3.97-4.06 N over the four", number: "4.06",
   value: 'max(metrics["scenarios"]["collision"]["fl-vb-psmc"]["quasi_static_contact_force_n"], metrics["scenarios"]["collision"]["fl-vb-psmc-high-v"]["quasi_static_contact_force_n"], metrics["scenarios"]["collision"]["psmc"]["quasi_static_contact_force_n"], metrics["scenarios"]["collision"]["pd-sat"]["quasi_static_contact_force_n"])'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "the same within 1.9 % for every controller",
   value: '100 * max(claim(5)["vs_psmc"], claim(5)["vs_pd_sat"], claim(6))'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "under FL-VB-PSMC, 2.8e-3, is",
   value: 'metrics["scenarios"]["collision"]["fl-vb-psmc"]["contact_strain_max"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "peak is 28 % below PD-sat's", value: '100 * claim(4)["peak"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "over the 2.7 s contact is only 3 % lower",
   value: 'metrics["scenarios"]["collision"]["fl-vb-psmc"]["contact_duration_s"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "over the 2.7 s contact is only 3 % lower", number: "3", value: '100 * claim(4)["impulse"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "(90 N vs 123 N on this run)",
   value: 'metrics["scenarios"]["collision"]["fl-vb-psmc"]["sampled_peak_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "(90 N vs 123 N on this run)", number: "123",
   value: 'metrics["scenarios"]["collision"]["pd-sat"]["sampled_peak_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "peaks are 119 N and 240 N",
   value: 'metrics["scenarios"]["collision"]["fl-vb-psmc"]["raw_peak_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "peaks are 119 N and 240 N", number: "240",
   value: 'metrics["scenarios"]["collision"]["pd-sat"]["raw_peak_contact_force_n"]'}
- {page: docs/verify.md, kind: simulated, node: *S, text: "final angle by 1.005 deg (one crossing)",
   value: 'math.degrees(checks["collision.fl-vb-psmc.recovery_overshoot_rad"])'}
- {page: docs/verify.md, kind: computed, node: *C, text: "(GM 0.9 dB, PM 2.3 deg in design's",
   value: 'paper_keep["per_payload"][0]["strain_loop_gm_db"]'}
- {page: docs/verify.md, kind: computed, node: *C, text: "(GM 0.9 dB, PM 2.3 deg in design's", number: "2.3",
   value: 'paper_keep["per_payload"][0]["strain_loop_pm_deg"]'}
# verify.md, Performance: rows keyed by the labels tests/benchmarks/bench_verify.py prints
- {page: docs/verify.md, kind: measured, node: tests/benchmarks/bench_verify.py::test_bench_verify_and_tune,
   text: "machine, one run (16 Dec 2026, load average", label: "load average (1 min) after the runs"}
- {page: docs/verify.md, kind: measured, node: tests/benchmarks/bench_verify.py::test_bench_verify_and_tune,
   text: "the benchmark prints the load beside them):", label: "load average (1 min) after the runs"}
- {page: docs/verify.md, kind: measured, node: tests/benchmarks/bench_verify.py::test_bench_verify_and_tune,
   text: "| `fltune verify PARAMS` (all scenarios, payload corners), 1 job |", label: "fltune verify (all scenarios, payload corners), 1 job"}
- {page: docs/verify.md, kind: measured, node: tests/benchmarks/bench_verify.py::test_bench_verify_and_tune,
   text: "| the same, `--jobs 2` |", label: "fltune verify (all scenarios, payload corners), 2 jobs"}
- {page: docs/verify.md, kind: measured, node: tests/benchmarks/bench_verify.py::test_bench_verify_and_tune,
   text: "| `fltune verify PARAMS --report DIR --jobs 2` |", label: "fltune verify --report, 2 jobs"}
- {page: docs/verify.md, kind: measured, node: tests/benchmarks/bench_verify.py::test_bench_verify_and_tune,
   text: "| `fltune tune` on the paper recipe (identify, design", label: "fltune tune (default: Monte Carlo 16, 1 job)"}
- {page: docs/verify.md, kind: measured, node: tests/benchmarks/bench_verify.py::test_bench_monte_carlo_throughput,
   text: "| Monte Carlo in-process (`--jobs 1`), 119 runs", label: "runs/s"}
- {page: docs/verify.md, kind: measured, node: tests/benchmarks/bench_verify.py::test_bench_monte_carlo_throughput,
   text: "| Monte Carlo `--jobs 2`, 119 runs |", label: "runs/s"}
# --------------------------------------------------------------------------- firmware-integration.md
- {page: docs/firmware-integration.md, kind: measured, node: tests/test_export_c.py::test_float_runtime_within_tolerance_no_drift,
   text: "angle amplified by the PID's high-frequency gain:", label: "float runtime vs Python: max |dtau|"}
- {page: docs/firmware-integration.md, kind: measured, node: tests/test_export_c.py::test_float_runtime_within_tolerance_no_drift,
   text: "proxy angle within 1/8 encoder count (measured", label: "max |dproxy|"}
- {page: docs/firmware-integration.md, kind: measured, node: tests/benchmarks/bench_export_c.py::test_instructions_per_step,
   text: "| float, `paper-al-beam` design (1 biquad, 73-point table, 9-row payload schedule) |", label: "instr/step (callgrind inclusive)"}
- {page: docs/firmware-integration.md, kind: measured, node: tests/benchmarks/bench_export_c.py::test_instructions_per_step,
   text: "| double, same |", label: "instr/step (callgrind inclusive)"}
- {page: docs/firmware-integration.md, kind: measured, node: tests/benchmarks/bench_export_c.py::test_instructions_per_step,
   text: "| float, test fixture (1 biquad, 37-point table) |", label: "instr/step (callgrind inclusive)"}
- {page: docs/firmware-integration.md, kind: measured, node: tests/benchmarks/bench_export_c.py::test_instructions_per_step,
   text: "| hand PID + 1 biquad / + 2 biquads (baseline) |", label: "baseline (same run): hand PID + 1 biquad"}
- {page: docs/firmware-integration.md, kind: measured, node: tests/benchmarks/bench_export_c.py::test_option_costs,
   text: "| filtered derivative (`derivative_filter.cutoff_hz`) |", label: "instr/step ("}
- {page: docs/firmware-integration.md, kind: measured, node: tests/benchmarks/bench_export_c.py::test_option_costs,
   text: "| first-order deflection map (general path, a second `cos`) |", label: "instr/step ("}

# ------------------------------------------------------------------------------ robot-description.md
- {page: docs/robot-description.md, kind: computed, node: *C, text: "| 6.56 Hz (mu = 0.386) |", value: 'model["clamped_modes"][0]["frequency_hz"]'}
- {page: docs/robot-description.md, kind: computed, node: *C, text: "| 4.09 Hz (above the 2.3 Hz human band) |",
   value: 'identified("steel-strip-long")["clamped_modes"][0]["frequency_hz"]'}
- {page: docs/robot-description.md, kind: computed, node: *C, text: "| 11.37 Hz (8.2 Hz at 1 kg) |",
   value: 'identified("carbon-tube-heavy")["clamped_modes"][0]["frequency_hz"]'}
- {page: docs/robot-description.md, kind: computed, node: *C, text: "(8.2 Hz at 1 kg) |",
   value: 'build(recipe("carbon-tube-heavy").with_payload_mass(1.0))["clamped_modes"][0]["frequency_hz"]'}
- {page: docs/robot-description.md, kind: computed, node: *C, text: "| 4.88 Hz clamped; pinned-hub higher |",
   value: 'identified("pinned-hub-explicit")["clamped_modes"][0]["frequency_hz"]'}
- {page: docs/robot-description.md, kind: computed, node: *C, text: "with the tip mass at 6.56 Hz",
   value: 'model["clamped_modes"][0]["frequency_hz"]'}
- {page: docs/robot-description.md, kind: computed, node: *C, text: "12 mm x 3.2 mm puts", number: "12", value: '1e3 * robot.link.section.width_m'}
- {page: docs/robot-description.md, kind: computed, node: *C, text: "12 mm x 3.2 mm puts", number: "3.2", value: '1e3 * robot.link.section.thickness_m'}
# ------------------------------------------------------------------------------------ performance.md
# every row and sentence keyed by its label, so that re-measured values keep their entry
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "| simulation, paper collision scenario, 3 modes, 10 s, compiled loop |", label: "etd / rk4 speed"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "| simulation, 1 mode / 6 modes |", label: "etd / rk4 speed"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "| ODE evaluations per 1 ms sample, 3 modes |", label: "ODE calls/sample"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_before_after.py::test_bench_before_after,
   text: "| Monte Carlo, robustness scenario, one core, N = 100 + 19 corners |", label: "Monte Carlo N=100 (+19 corners)"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_before_after.py::test_bench_before_after,
   text: "| same, marginal rate of a Monte Carlo sample (corners' fixed cost out) |", label: "marginal"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_before_after.py::test_bench_before_after,
   text: "| `fltune design`, paper recipe, wall (imports of its libraries: 1.27 s) |", label: "design / imports"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_before_after.py::test_bench_before_after,
   text: "| `fltune design --pid auto`, wall |", label: "--pid auto x"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_before_after.py::test_bench_before_after,
   text: "| `fltune tune`, paper recipe, warm, wall |", label: "tune stages"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_export_c.py::test_instructions_per_step,
   text: "| C `fltune_step`, float, -O2, callgrind |", label: "instr/step (callgrind inclusive)"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "| hand-written C loop of the same model and RK4 (the issue's reference) |", label: "etd / rk4 speed"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "no longer set by the third mode (980 rad/s) or the current loop (6283 rad/s): it is 1 free / 3 contact", label: "substeps free/contact"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "sub-steps per 1 ms on the paper recipe, against 10 / 15 for RK4.", label: "substeps free/contact"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "the fast path at 3 modes, and", label: "compiled/fast"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "beside the new one in the same process, both with the new integrator. At load 1.0, N = 100 ran at", label: "old route"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "29.5 samples/s by the old route and 60.0 by the new (best round 65.9/s).", label: "new route"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "| compiled simulation loop |", label: "simulation loop"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "| perturbed model |", label: "perturbed model"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "| metrics |", label: "metrics"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "| linear analysis |", label: "linear analysis"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "| everything else (`prepare`, unpacking the outputs, scheduling) |", label: "rest (prepare, unpack, scheduling)"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "| Monte Carlo on 2 local Dask workers, N = 1000, kept cluster after start-up |", label: "scaling once started"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "| fltune's settings (guided batches; worker settings below) |", label: "fltune's settings"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "| guided batches, Dask's worker defaults |", label: "Dask's worker defaults"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "| before: batches of at most 16, Dask's worker defaults |", label: "before (batches of <= 16, Dask's defaults)"}
- {page: docs/sweep.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "Carlo in-process takes 8-11 % more CPU per sample under it", label: "glibc trim threshold"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "time from the first start to the last finish). fltune's two workers reach 97 % of that. Two", label: "ceiling, this workload"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "- One core in-process spends 10.13 ms of the whole process's CPU per run, the workers' task threads", label: "task-thread CPU"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "10.27 ms. The engine's compute time alone (task preparation and the client's connection taken out)", label: "task-thread CPU"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "compiled loops, gives x1.75 (its start-up, 1.5 s, reported apart).", label: "scaling, new cluster"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "11.47 ms, 12 % more than with fltune's, and the scaling drops to x1.58. The parts", label: "warm 2-worker settings"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "11.31 ms of CPU per sample under it against 10.21 ms without (x1.108), and 10.01 ms (x0.981) once", label: "glibc trim threshold"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "- the profiler, ticks and monitors: an idle 2-worker cluster's client process used 4.6 % of a core", label: "idle 2-worker cluster"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "and each worker 3.1 % with Dask's defaults, against 1.4 % and 0.5-0.6 % with fltune's settings.", label: "idle 2-worker cluster"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_monte_carlo.py::test_bench_monte_carlo,
   text: "**Two workers.** `tests/benchmarks/bench_monte_carlo.py` with N = 1000 (1019 samples with the 19", label: "with the payload corners"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_before_after.py::test_bench_before_after,
   text: "- **Stage times** (last round, as tune prints them): identify 0.3 s, design 1.5 s, design (other", label: "tune stages"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_before_after.py::test_bench_before_after,
   text: "gains) 1.8 s, verify 2.2 s, report 2.4 s, verify (other gains) 0.9 s.", label: "tune stages"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_before_after.py::test_bench_before_after,
   text: "overlap the others. The process and its children used 12.9 s of CPU for 7.1 s of wall time.", label: "CPU incl. children"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "(medians of 3 for the commands, of 5 for the simulation loops): the simulation rows at 19:36 UTC, the", label: "interleaved rounds"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_before_after.py::test_bench_before_after,
   text: "command and Monte Carlo rows at 20:03-20:06 UTC", label: "load average (1 min) after the runs"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_before_after.py::test_bench_before_after,
   text: "columns were measured on 16 Dec 2026 on an idle machine (load average 0.7-1.4), in the same rounds", label: "load average (1 min) after the runs"}
- {page: docs/performance.md, kind: measured, node: tests/benchmarks/bench_before_after.py::test_bench_before_after,
   text: "Simulations of one tune: 157 before, 131 after.", label: "tune stages"}
# ---------------------------------------------------------------------------------- identification.md
- {page: docs/identification.md, kind: computed, node: *C, text: "three fitted modes (6.5647, 51.566, 156.20 Hz;", number: "6.5647", value: 'ringdown_fit[0][0]'}
- {page: docs/identification.md, kind: computed, node: *C, text: "three fitted modes (6.5647, 51.566, 156.20 Hz;", number: "51.566", value: 'ringdown_fit[1][0]'}
- {page: docs/identification.md, kind: computed, node: *C, text: "three fitted modes (6.5647, 51.566, 156.20 Hz;", number: "156.20", value: 'ringdown_fit[2][0]'}
- {page: docs/identification.md, kind: computed, node: *C, text: "damping 0.01001, 0.00510, 0.00595)", number: "0.01001", value: 'ringdown_fit[0][1]'}
- {page: docs/identification.md, kind: computed, node: *C, text: "damping 0.01001, 0.00510, 0.00595)", number: "0.00510", value: 'ringdown_fit[1][1]'}
- {page: docs/identification.md, kind: computed, node: *C, text: "damping 0.01001, 0.00510, 0.00595)", number: "0.00595", value: 'ringdown_fit[2][1]'}
- {page: docs/identification.md, kind: computed, node: *C, text: "(0.10868 kg m^2, 0.04918 N m s/rad, 0.10063 N m)", number: "0.10868", value: 'motor_fit[0]'}
- {page: docs/identification.md, kind: computed, node: *C, text: "(0.10868 kg m^2, 0.04918 N m s/rad, 0.10063 N m)", number: "0.04918", value: 'motor_fit[1]'}
- {page: docs/identification.md, kind: computed, node: *C, text: "(0.10868 kg m^2, 0.04918 N m s/rad, 0.10063 N m)", number: "0.10063", value: 'motor_fit[2]'}
- {page: docs/identification.md, kind: computed, node: *C, text: "mode 6.6 Hz), with enough torque", value: 'model["clamped_modes"][0]["frequency_hz"]'}
- {page: docs/identification.md, kind: computed, node: *C, text: "failed: 0.02677 (must be >= 0.9)", number: "0.02677", value: 'motor_fit_flipped_r2'}
- {page: docs/identification.md, kind: computed, node: *C, text: "a flipped torque sign (R^2 ~ 0.03)", number: "0.03", value: 'motor_fit_flipped_r2'}
# the Accuracy table and the sentences on measured accuracy: statistics over seeds that the tests print
- {page: docs/identification.md, kind: measured, node: tests/test_ident_log_formats.py::test_strain_formats_read_the_same_arrays_as_the_plain_csv,
   text: "each one reads into the same arrays (to at most", label: "arrays vs plain CSV"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_log_formats.py::test_identification_is_the_same_on_every_strain_format,
   text: "relative in damping on every strain format", label: "strain formats vs plain CSV"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_log_formats.py::test_identification_is_the_same_on_every_motor_format,
   text: "motor formats (the test allows", label: "motor formats vs plain CSV"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_modal.py::test_ambient_excitation_joint_held,
   text: "Measured on 120 s at 200 Hz, 20 dB, 2 seeds (a small sample): f1 within", label: "ambient 120 s at 200 Hz, 20 dB, 2 seeds"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_strain_check.py::test_simulated_motor_log_gives_slope_one,
   text: "flexible link (nonlinear, eq. 3; 8 s motor log, seed 3) the slope is", label: "strain gauge check on the simulator's motor log"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_modal.py::test_seeded_batch_20db_offset_drift_accuracy_and_coverage,
   text: "| ring-down, 20 seeds, 20 dB, offset 2e-4 + drift 1.5e-5/s, 4 s at 1 kHz: f1 error |", label: "max f1 error"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_modal.py::test_seeded_batch_20db_offset_drift_accuracy_and_coverage,
   text: "| same: zeta1 error |", label: "max zeta1 error"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_modal.py::test_seeded_batch_20db_offset_drift_accuracy_and_coverage,
   text: "| same: zeta1 error |", label: "mode 2 max f2 error"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_modal.py::test_seeded_batch_20db_offset_drift_accuracy_and_coverage,
   text: "| 95 % intervals containing the truth |", label: "95 % intervals containing the truth"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_modal.py::test_few_hundred_samples,
   text: "| 400 samples at 200 Hz (2 s), 20 dB, 5 seeds |", label: "ringdown 400 samples at 200 Hz, 5 seeds"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_motor.py::test_friction_and_inertia_within_5_percent_with_gravity,
   text: "| motor, paper joint, encoder 2.1e-5 rad, 6 s, torque noise 30 dB, gravity (seeds 0 and 1) |", label: "motor 30 dB gravity seed"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_motor.py::test_bare_joint_20db_torque_noise,
   text: "| bare joint (no gravity), 6 s, 20 dB torque noise (seed 5) |", label: "motor 20 dB bare joint seed 5"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_motor.py::test_noise_free_recovery_is_exact_to_1e_3,
   text: "| noise-free motor log |", label: "motor noise-free: max relative error"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_sim_crosscheck.py::test_motor_fit_on_simulator_log_with_flexible_link,
   text: "| nonlinear simulator (fltune.sim, flexible link, gravity, encoder), 6 s, 30 dB |", label: "motor fit on the simulator's log"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_sim_crosscheck.py::test_simulator_tap_equals_closed_form,
   text: "| simulator tap (joint locked) vs closed-form modal sum |", label: "simulator tap vs closed-form modal sum"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_modal.py::test_ambient_excitation_joint_held,
   text: "| ambient, 120 s at 200 Hz, 20 dB (2 seeds) |", label: "ambient 120 s at 200 Hz, 20 dB, 2 seeds"}
- {page: docs/identification.md, kind: measured, node: tests/test_ident_calibrate.py::test_first_frequency_equals_measurement_and_others_scale_by_sqrt_ei,
   text: "| calibration |", label: "calibration: rebuilt f1 vs measured"}
# -------------------------------------------------------------------------------------- simulator.md
# error tables: rows keyed by their case, values as tests/test_sim_integrator.py and tests/test_sim_physics.py print them
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_integrator.py::test_default_step_against_a_fine_reference,
   text: "| 1 mode, collision |", label: "etd {e_new[key]:.2e}"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_integrator.py::test_default_step_against_a_fine_reference,
   text: "| 3 modes, collision |", label: "etd {e_new[key]:.2e}"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_integrator.py::test_default_step_against_a_fine_reference,
   text: "| 6 modes, collision |", label: "etd {e_new[key]:.2e}"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_integrator.py::test_default_step_against_a_fine_reference,
   text: "| 3 modes, free motion |", label: "etd {e_new[key]:.2e}"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_integrator.py::test_default_step_against_a_fine_reference,
   text: "| 6 modes, free motion |", label: "etd {e_new[key]:.2e}"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_integrator.py::test_default_step_against_a_fine_reference,
   text: "| 3 modes, human push |", label: "etd {e_new[key]:.2e}"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_integrator.py::test_default_step_against_a_fine_reference,
   text: "| 1 mode, human push |", label: "etd {e_new[key]:.2e}"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_integrator.py::test_default_step_against_a_fine_reference,
   text: "Paper recipe, 1 kHz: 1 free / 3 contact at 1", label: "modes, {kind}: etd"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_integrator.py::test_default_step_against_a_fine_reference,
   text: "Paper recipe, 1 kHz, 3 modes: 10 sub-steps free", label: "modes, {kind}: etd"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_physics.py::test_halving_the_step_changes_results_below_tolerance,
   text: "| halving the step, PD closed loop, free motion with Coulomb friction (2 s) |", label: "halving the step, {integrator}"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_physics.py::test_halving_the_step_changes_results_below_tolerance,
   text: "| halving the step, PD closed loop through repeated impacts on the stop |", label: "halving the step, {integrator}"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_physics.py::test_energy_conserved_without_damping_and_input,
   text: "| undamped, no input, 10 s, without / with gravity |", label: "energy drift, undamped"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_physics.py::test_recipe_model_locked_joint_frequencies,
   text: "| same on the paper recipe (payload mass + rotary inertia) |", label: "recipe, locked joint"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_physics.py::test_very_stiff_link_is_the_rigid_pendulum,
   text: "| very stiff link (`E x 1e4`), released from horizontal |", label: "very stiff link vs rigid pendulum"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_physics.py::test_tip_impact_speeds_up_a_light_hub_and_balances_angular_momentum,
   text: "| tip impact, free joint, no gravity |", label: "tip impact, hub"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_physics.py::test_static_gravity_deflection_converges_to_closed_form,
   text: "| uniform cantilever, no payload (mu = 0) |", label: "static tip deflection truncation, cantilever"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_physics.py::test_static_gravity_deflection_converges_to_closed_form,
   text: "| with tip mass, mu = 0.37 |", label: "static tip deflection truncation, cantilever"}
- {page: docs/simulator.md, kind: measured, node: tests/test_sim_physics.py::test_recipe_model_static_deflection_closed_form,
   text: "| paper recipe (mu = 0.39, J = 1e-7 kg m^2) |", label: "static tip deflection truncation, paper recipe"}
- {page: docs/simulator.md, kind: computed, node: *C, text: "converges more slowly: -4.4 %,",
   value: '(d := identified("paper-al-beam", 1)) and 100 * (sum(e * m["strain_per_modal_coordinate"] for e, m in zip(d["gravity"]["modal_coordinates"], d["modes"])) / d["gravity"]["static_strain_at_gauge"] - 1)'}
- {page: docs/simulator.md, kind: computed, node: *C, text: "+0.20 %, +0.10 % for n = 1, 3, 6", number: "+0.20",
   value: '(d := identified("paper-al-beam", 3)) and 100 * (sum(e * m["strain_per_modal_coordinate"] for e, m in zip(d["gravity"]["modal_coordinates"], d["modes"])) / d["gravity"]["static_strain_at_gauge"] - 1)'}
- {page: docs/simulator.md, kind: computed, node: *C, text: "+0.20 %, +0.10 % for n = 1, 3, 6", number: "+0.10",
   value: '(d := identified("paper-al-beam", 6)) and 100 * (sum(e * m["strain_per_modal_coordinate"] for e, m in zip(d["gravity"]["modal_coordinates"], d["modes"])) / d["gravity"]["static_strain_at_gauge"] - 1)'}
- {page: docs/simulator.md, kind: computed, node: *C, text: "by a count (2.1e-5 rad on the paper recipe)", value: 'robot.joint.encoder_resolution_rad'}
- {page: docs/simulator.md, kind: computed, node: *C, text: "third mode at 980 rad/s", value: 'model["modes"][2]["omega_rad_s"]'}
# Speed: rows and sentences keyed by their label, values from the lead's idle run of tests/benchmarks/bench_sim_loops.py
- {page: docs/simulator.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "measured 16 Dec 2026 on an idle", label: "load average"}
- {page: docs/simulator.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "| 1 | 1/3 |", label: "etd / rk4 speed"}
- {page: docs/simulator.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "| 3 | 1/3 |", label: "etd / rk4 speed"}
- {page: docs/simulator.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "| 6 | 1/6 |", label: "etd / rk4 speed"}
- {page: docs/simulator.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "time gains less than the ODE-call count:", label: "ODE calls/sample"}
- {page: docs/simulator.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "fast path (the same sample function in chunks from Python, the same run) at 3 modes:",
   label: "fast etd (chunked, Python)"}
- {page: docs/simulator.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "the run of \"Speed\" above): the compiled loop is", label: "compiled/fast"}
- {page: docs/simulator.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "the fast path on the same generated code at 3 modes", label: "compiled/fast"}
- {page: docs/simulator.md, kind: measured, node: tests/benchmarks/bench_sim_loops.py::test_bench_sim_loops,
   text: "sub-step (paper recipe, 3 modes:", label: "ODE calls/sample"}
# Numbers with units that are not results. Each class says why; texts are matched against the figure
# as the scanner reads it (number and unit), on the pages named; sections exempt a whole section.
exempt:
- class: input
  reason: >-
    inputs of the bundled recipes and verify's default requirements (a sample rate, a payload range, a
    limit, a margin the design must meet): given by the user or by the requirements, not computed
  pages: "*"
  texts: ["1 kHz", "2 kHz", "2.3 Hz", "45 deg", "6 dB", "30 deg", "1 deg", "2 mm", "2 N m", "0-0.05 kg",
          "0.15 s", "0.95 V"]
- class: rule
  reason: >-
    constants of a method, option defaults and test tolerances stated where the method is described (a
    search step, a refinement factor, a plot range, a convergence tolerance, a vector length, a
    progress interval): written in the code, not measured
  pages: [docs/design.md, docs/contracts.md, docs/firmware-integration.md, docs/theory-controllers.md,
          docs/theory-modal-model.md]
  texts: ["10 %", "1 %", "3 %", "1.5x", "1.6x", "0.5 rad", "1 s", "1 rad", "1e-6 rad", "0.05 rad", "1 um",
          "2 s", "16 samples", "60 s", "10 s", "0.01 ms", "16 x", "50 %"]
- class: definition
  reason: units and conventions (the -3 dB edge, a phase wrap, a conversion factor), not figures
  pages: [docs/design.md, docs/contracts.md]
  texts: ["-3 dB", "-180 deg", "1000 x"]
- class: input
  reason: the axis values of recipes/sweep-paper-section.yaml, the worked example's inputs
  pages: [docs/sweep.md]
  texts: ["3.0 mm", "3.2 mm", "3.5 mm", "4.0 mm", "3 rad/s", "2.5 rad/s"]
- class: rule
  reason: >-
    the sweep engine's rules and defaults (the Monte Carlo batch size, the time-limit default of a
    verify point with 16 samples, Dask's restart grace period and worker-ttl default)
  pages: [docs/sweep.md]
  texts: ["4 x", "3616 s", "4 s", "5 min", "1 %"]
- class: rule
  reason: >-
    Dask's worker defaults and the settings fltune's LocalClusters use instead (fltune/scale/worker_env.py):
    configuration values, not measurements
  pages: [docs/sweep.md]
  texts: ["10 ms", "20 ms", "500 ms", "100 ms", "200 ms", "2 s"]
- class: input
  reason: >-
    the paper recipe's inputs quoted beside the scenario geometry and the results (V, F, L, the nominal
    and heaviest payload, the rotor inertia the sensitivity sweeps, the default load-cell bandwidth)
  pages: [docs/verify.md]
  texts: ["3 rad/s", "7.9 N m", "0.5 m", "0.05 kg", "0.02 kg", "1.81e-5 kg m^2", "30 Hz"]
- class: rule
  reason: >-
    scenario definitions, fixed before any run by fltune.stages.verify.scenarios (durations, positions,
    push sizes, windows, the hold angle, the uncertainty ranges' factors), with their values on the paper
    recipe in brackets; verify's option defaults (Monte Carlo count, progress interval, hysteresis)
  pages: [docs/verify.md]
  sections: ["`free_motion` (Figs. 4-5)", "`collision` (Fig. 6)", "`human_push` (Fig. 7)"]
  texts: ["1.5 V", "2 s", "0-2 samples", "1.5 s", "0.5 s", "0.5 deg", "22.5 deg", "0.05 rad", "16 samples",
          "0.7 x", "1.3 x"]
- class: rule
  reason: >-
    inputs and tolerances of the tests named beside them (a sabotage's factor, a constructed excursion, a
    contact-force limit below and above the statics floor, the ring-down cross-check's tolerances)
  pages: [docs/verify.md]
  texts: ["3x", "0.1 rad", "2 N", "1e4 N", "0.5 %", "5 %"]
- class: closed-form
  reason: the statics floor F_c / L of the contact force (the shared 2 N m over the 0.5 m link), stated with its formula
  pages: [docs/verify.md]
  texts: ["4 N"]
- class: paper
  reason: the paper's settings and figures (Sec. IV-V) quoted beside fltune's
  pages: [docs/verify.md]
  texts: ["5 rad/s", "5.3 rad/s", "144 deg", "2.51 rad", "0.1 s"]
- class: reference
  reason: >-
    instrument ranges quoted from the reference notes (bench-models.md, "Instruments") as the source of
    the load-cell default: ranges of real hardware, not results
  pages: [docs/verify.md]
  texts: ["0.5-5 kHz", "10-100 Hz"]
- class: definition
  reason: units and conventions (the -3 dB edge of a band-pass), not figures
  pages: [docs/verify.md]
  texts: ["-3 dB"]
- class: bound
  reason: plausibility bounds of the input ranges (fltune.limits), refused outside them
  pages: [docs/contracts.md]
  texts: ["10 Hz", "100 kHz"]
- class: input
  reason: >-
    the robot file's reference: field definitions, units, bounds, materials' data sheets and the
    annotated recipe are inputs, not results (the computed frequencies of the recipes are listed above)
  pages: [docs/robot-description.md]
  sections: ["Units", "Sign conventions", "Fields", "Errors", "Limits", "Materials", "Annotated example"]
- class: input
  reason: dimensions and masses of the bundled recipes, as the recipe files give them
  pages: [docs/robot-description.md]
  texts: ["0.9 m", "30 x", "4 mm", "25 x", "1.5 mm", "1 m", "0.5 kg", "0.2-1.0 kg", "1 kg"]
- class: input
  reason: >-
    torque delays of the uncertainty (the default 0-2 samples, a bench declared 0-1, the corner's 2):
    inputs of the robustness corners, not results
  pages: [README.md, docs/verify.md]
  texts: ["2 samples", "0-1 samples"]
- class: paper
  reason: figures quoted from the paper, beside the figure fltune computes for them
  pages: "*"
  texts: ["32 %", "6.5 Hz"]
- class: target
  reason: targets and reference figures quoted from issue 16 (a speed asked for, the issue's hand-written C loop)
  pages: [docs/performance.md]
  texts: ["500x", "2x", "353-457x", "758x", "54x"]
- class: rule
  reason: the benchmark scenario's definition (duration, load-cell position)
  pages: [docs/performance.md]
  texts: ["10 s", "0.6 rad", "0-4 s"]
- class: closed-form
  reason: >-
    a consequence of a formula stated beside it (the bridge nonlinearity GF eps/2, the interpolation
    error c_g h^2/8, the triple-pole rule's overshoot), or a hand estimate labelled as one with its
    derivation on the page
  pages: [docs/design.md, docs/firmware-integration.md]
  texts: ["0.1 %", "1.2 V", "20 instructions", "1e-3 N m"]
  sections: ["Cortex-M4F estimate"]
- class: rule
  reason: >-
    identification's method constants, check thresholds and option defaults, stated where the method
    is described (fltune/ident/*.py: a tolerance on the time step, a clipping run, an SNR gate, a
    window ratio, a matching radius, a filter quantile, the excitation band, the locked-joint inertia)
  pages: [docs/identification.md]
  texts: ["1 %", "3 %", "8 %", "10 dB", "1.5 x", "20 %", "2500 samples", "95 %", "15 %", "25 %",
          "5e-3 m/m", "99 %", "0.3-4 Hz", "5-10 s", "1-99 %", "10 %", "0.2 Hz", "1e7 kg m^2", "100x"]
- class: bound
  reason: >-
    the log reader's and fltune simulate's plausibility bounds (fltune/ident/logs.py, LOG_RATE_RANGE_HZ,
    the option checks) and the inputs they are shown refusing (a 1 kHz log read as 1 Hz, steps of
    1e-300 s): refused outside them, not computed
  pages: [docs/identification.md]
  texts: ["10 Hz", "1 MHz", "1 Hz", "1e6 samples", "1e3 rad", "1e6 N m", "1e4 A", "1e-300 s", "1e300 s"]
- class: definition
  reason: units (microstrain, TwinCAT's timestamp tick), not figures
  pages: [docs/identification.md]
  texts: ["1e-6 m/m", "100 ns"]
- class: input
  reason: the duration of the example ring-down log (recipes/logs, `fltune simulate --duration 4`)
  pages: [docs/identification.md]
  texts: ["4 s"]
- class: rule
  reason: >-
    simulator constants and option defaults (the mapaccum chunk, the Stribeck velocity, the end-stop
    stiffness, the load-cell bandwidth) and the inputs and tolerances of the tests named beside them
    (durations, the reference's 4x sub-steps, a 100 kHz run, a 0.5 N m/s ramp, the "within" bounds of
    tests/test_sim_bench_plant.py and the bound row of the integrator table)
  pages: [docs/simulator.md]
  texts: ["1000 samples", "0.05 rad/s", "1e4 N", "30 Hz", "100 kHz", "4x", "0.9 s", "0.1 %", "1 %",
          "1 s", "2 s", "10 s", "0.2 %", "2 %", "10 %", "0.5 N"]
- class: input
  reason: >-
    the paper recipe's inputs (peak torque, max_speed, the higher modes' structural damping, the gauge
    position)
  pages: [docs/simulator.md]
  texts: ["7.9 N m", "8 rad/s", "0.5 %", "0.05 m"]
- class: closed-form
  reason: >-
    consequences of a formula or of figures on the page, or hand estimates labelled as such: the
    static contact force tau/L (7.9 N m over 0.5 m), the default contact stiffness as a load cell's
    range (2e5 N/m: 50 N over 0.25 mm) and the effective tip mass of its damping-ratio estimate, the
    RK4 damping's (omega h)^5 scaling between 0.2 and 0.1, the ratio of the printed sub-step counts
  pages: [docs/simulator.md]
  texts: ["16 N", "50 N", "0.25 mm", "0.05 kg", "32x", "5-60x"]

# Pages whose figures are not audited yet: the scan reports their count and skips them (entries listed
# for them above are still checked).
unaudited: []
