# Reproduces the paper's lock-in-place example (section 5.1, Fig. 5-7): aileron and then
# elevator locked off their trim (aileron within the paper's +-5 deg), 150 s.
name: paper_lip
duration_s: 150
seed: 2
initial: {airspeed_mps: 30, altitude_m: 300}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
faults:
  - {surface: aileron, kind: lock_in_place, start_s: 30, end_s: 45, position_deg: 3}
  - {surface: elevator, kind: lock_in_place, start_s: 80, end_s: 95, position_deg: 0}
# fdd preset: robust (the default, meets the targets against our plant); preset: paper runs the
# paper's classifier exactly. The README's results give both side by side.
fdd: {preset: robust}
report: {skip_initial_s: 10, clear_grace_s: 2}
