# Base of the environment sweeps (turbulence, wind, manoeuvres): 120 s at 30 m/s, the
# paper's noise; each sweep varies the air, the manoeuvre and the fault.
name: environment_base
duration_s: 120
seed: 1
initial: {airspeed_mps: 30, altitude_m: 300}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
faults:
  - {surface: aileron, kind: lock_in_place, start_s: 60, end_s: 90, position_deg: 3}
fdd: {preset: robust}
report: {skip_initial_s: 10, clear_grace_s: 2}
