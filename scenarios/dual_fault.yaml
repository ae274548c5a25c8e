# Both surfaces faulty at once (the paper's future work): an aileron lock from 40 s, an
# elevator float from 55 s, overlapping over [55, 70] s; each alone before and after.
# The primary bank carries the fourth hypothesis (aileron+elevator, a 10-state filter);
# compared: the three-mode bank, the EKF and IMM banks with four modes, and the two
# single-filter detectors (which name both surfaces by their own rules).
name: dual_fault
duration_s: 120
seed: 5
initial: {airspeed_mps: 30, altitude_m: 300}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
faults:
  - {surface: aileron, kind: lock_in_place, start_s: 40, end_s: 70, position_deg: 2}
  - {surface: elevator, kind: floating, start_s: 55, end_s: 85, amplitude_deg: 4}
fdd:
  preset: robust
  modes: [none, aileron, elevator, aileron+elevator]
compare:
  - {name: three_modes, fdd: {preset: robust}}
  - {name: ekf_bank, fdd: {method: mmae_ekf, modes: [none, aileron, elevator, aileron+elevator]}}
  - {name: imm, fdd: {method: imm, modes: [none, aileron, elevator, aileron+elevator]}}
  - {name: chi2, fdd: {method: residual_chi2, modes: [none, aileron, elevator, aileron+elevator]}}
  - {name: surface_est, fdd: {method: surface_estimate, modes: [none, aileron, elevator, aileron+elevator]}}
