# Fault-free flight at the paper's noise, 150 s: any confirmed declaration is a false alarm.
name: no_fault
duration_s: 150
seed: 3
initial: {airspeed_mps: 30, altitude_m: 300}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
# fdd preset: robust (the default, meets the targets against our plant); preset: paper runs the
# paper's classifier exactly. The README's results give both side by side.
fdd: {preset: robust}
report: {skip_initial_s: 10, clear_grace_s: 2}
