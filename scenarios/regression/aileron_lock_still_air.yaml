# Regression: run 0 of scenarios/sweeps/envelope_faults.yaml (the aileron locked at -2 deg
# at 35 m/s in still air, reconfiguration on): the hardening leaves still air alone, so the
# delay is the same before and after.
name: aileron_lock_still_air
duration_s: 120
seed: 694379151
initial: {airspeed_mps: 35.260763685251646, altitude_m: 743.2595423418423}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
environment:
  turbulence: null
  wind_ned_mps: [-3.434959661654943, -2.3646580849171537, 0.0]
  gusts:
  - start_s: 65.67774395000204
    rise_s: 1.0
    hold_s: 1.0
    fall_s: 1.0
    magnitude_mps: 0.8022981098545034
    direction_ned: [-0.3364092558816576, 0.949943598569085, -0.9061459496460935]
autopilot:
  reconfigure: true
  schedule:
  - {at_s: 30, roll_deg: -27.600836157336047}
  - {at_s: 55, roll_deg: 0, airspeed_mps: 29.096134077077657}
  - {at_s: 75, altitude_m: 365.889140364328}
fdd: {preset: robust}
faults:
- {surface: aileron, kind: lock_in_place, start_s: 46.249266562921854, end_s: 120,
  position_deg: -2}
report: {skip_initial_s: 10, clear_grace_s: 2}
