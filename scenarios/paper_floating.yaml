# Reproduces the paper's floating-fault example (Yang et al. 2014, section 5.1, Fig. 2-4):
# aileron floating +-7 deg over [30, 40] s, elevator floating +-8 deg over [50, 65] s.
name: paper_floating
duration_s: 90
dt_s: 0.01
seed: 1
aircraft: arcaa_uas
initial: {airspeed_mps: 30, altitude_m: 300}
autopilot:
  targets: {airspeed_mps: 30, altitude_m: 300, roll_deg: 0}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
faults:
  - {surface: aileron, kind: floating, start_s: 30, end_s: 40, amplitude_deg: 7}
  - {surface: elevator, kind: floating, start_s: 50, end_s: 65, amplitude_deg: 8}
# fdd preset: robust (the default, meets the targets against our plant); preset: paper runs the
# paper's classifier exactly. The README's results give both side by side.
fdd: {preset: robust, maf_window: 20, ratio_threshold: 14, confirm_probability: 0.95, confirm_samples: 10, probability_floor: 0.001}
report: {skip_initial_s: 10}
