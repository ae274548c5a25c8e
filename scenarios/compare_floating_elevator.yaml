# Every detector on the paper's noise-study flight (elevator floating +-4 deg, 150 s): the
# primary is the robust bank; compared: the paper's classifier, the EKF bank, the IMM, the
# chi-square residual test, the surface estimator and the bank with the fourth (both
# surfaces) hypothesis. R is held at the paper's nominal noise for every detector.
name: compare_floating_elevator
duration_s: 150
seed: 1
initial: {airspeed_mps: 30, altitude_m: 300}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
faults:
  - {surface: elevator, kind: floating, start_s: 60, end_s: 130, amplitude_deg: 4}
fdd:
  preset: robust
  assumed_noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
compare:  # each its own fdd section: nothing is inherited from the primary's
  - name: paper
    fdd: {preset: paper, assumed_noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}}
  - name: ekf_bank
    fdd: {method: mmae_ekf, assumed_noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}}
  - name: imm
    fdd: {method: imm, assumed_noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}}
  - name: chi2
    fdd: {method: residual_chi2, assumed_noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}}
  - name: surface_est
    fdd: {method: surface_estimate, assumed_noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}}
  - name: four_modes
    fdd: {modes: [none, aileron, elevator, aileron+elevator], assumed_noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}}
