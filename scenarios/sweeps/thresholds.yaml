# The trade-off between delay and false alarms: each detector's threshold drawn per run from
# six levels (the MMAE banks' ratio PT, the chi-square test's false-alarm probability, the
# surface estimator's k), on detection_stats' faults and fault-free flights, 120 s, with the
# sensor noise drawn up to half the noise study's top (R stays at the nominal noise): at the
# nominal noise no detector but the paper's false-alarms, so there is nothing to trade.
# compare indices: 0 paper, 1 ekf_bank, 2 imm, 3 chi2, 4 surface_est, 5 four_modes.
name: thresholds
base: ../compare_floating_aileron.yaml
runs: 120
seed: 31
vary:
  duration_s: {choice: [120]}
  faults:
    choice:
      - [{surface: aileron, kind: floating, start_s: 50, end_s: 110, amplitude_deg: 3}]
      - [{surface: aileron, kind: lock_in_place, start_s: 50, end_s: 110, position_deg: 2}]
      - [{surface: elevator, kind: floating, start_s: 50, end_s: 110, amplitude_deg: 4}]
      - [{surface: elevator, kind: lock_in_place, start_s: 50, end_s: 110, position_deg: 0}]
      - []
  faults.0.start_s: {uniform: [20, 90]}
  sensors.noise_std.velocity_mps: {uniform: [0.02, 0.3]}
  sensors.noise_std.angle_deg: {uniform: [0.02, 0.25]}
  sensors.noise_std.rate_dps: {uniform: [0.02, 0.25]}
  fdd.ratio_threshold: {choice: [2, 5, 14, 50, 200, 500]}
  compare.0.fdd.ratio_threshold: {choice: [2, 5, 14, 50, 200, 500]}
  compare.1.fdd.ratio_threshold: {choice: [2, 5, 14, 50, 200, 500]}
  compare.2.fdd.ratio_threshold: {choice: [2, 5, 14, 50, 200, 500]}
  compare.3.fdd.chi2_false_alarm_probability: {choice: [1.0e-2, 1.0e-3, 1.0e-4, 1.0e-5, 1.0e-6, 1.0e-8]}
  compare.4.fdd.surface_k_sigma: {choice: [2, 3, 4, 6, 8, 12]}
  compare.5.fdd.ratio_threshold: {choice: [2, 5, 14, 50, 200, 500]}
