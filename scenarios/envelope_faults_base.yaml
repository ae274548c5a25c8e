# Base of the envelope fault sweeps and searches: envelope_base.yaml with one fault held to
# the end and the autopilot reconfigured on the estimator's verdict (the primary detector).
name: envelope_faults_base
duration_s: 120
seed: 1
initial: {airspeed_mps: 30, altitude_m: 300}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
environment:
  turbulence: {severity: light}
  wind_ned_mps: [0.0, 0.0, 0.0]
  gusts:
    - {start_s: 60, rise_s: 1.0, hold_s: 1.0, fall_s: 1.0, magnitude_mps: 3, direction_ned: [0, 0, 1]}
autopilot:
  reconfigure: true
  schedule:
    - {at_s: 30, roll_deg: 20}
    - {at_s: 55, roll_deg: 0, airspeed_mps: 30}
    - {at_s: 75, altitude_m: 300}
fdd: {preset: robust}
faults:
  - {surface: aileron, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: 3}
report: {skip_initial_s: 10, clear_grace_s: 2}
