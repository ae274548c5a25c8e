# Base of the reconfiguration sweeps: a fault held to the end of a 150 s flight; the
# autopilot flies on the estimator's verdict (the primary detector, online). Its twin
# reconfiguration_off.yaml differs only in `reconfigure`, so the two sweeps fly the same
# drawn flights with and without.
name: reconfiguration_on
duration_s: 150
seed: 1
initial: {airspeed_mps: 30, altitude_m: 300}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
faults:
  - {surface: aileron, kind: lock_in_place, start_s: 40, end_s: 150, position_deg: 6}
autopilot: {reconfigure: true}
