# Base of the paper's noise study (section 5.2): elevator floating +-4 deg, 150 s.
name: paper_floating_elevator
duration_s: 150
seed: 1
initial: {airspeed_mps: 30, altitude_m: 300}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
faults:
  - {surface: elevator, kind: floating, start_s: 60, end_s: 130, amplitude_deg: 4}
# fdd preset: robust (the default, meets the targets against our plant); preset: paper runs the
# paper's classifier exactly. The README's results give both side by side.
# The filters are tuned once, for the paper's nominal noise: R stays there while a noise
# sweep ramps the true sensor noise (the paper's Fig. 8-9).
fdd:
  preset: robust
  assumed_noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
