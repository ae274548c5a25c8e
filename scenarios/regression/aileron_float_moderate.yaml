# Regression: run 4 of scenarios/sweeps/envelope_faults.yaml (an aileron floating +-8 deg at
# 29 m/s in moderate turbulence, reconfiguration on): still detected and isolated after the
# hardening, at the delay in tests/regression_expected.yaml (longer than before: the price
# of the longer confirmation in turbulence).
name: aileron_float_moderate
duration_s: 120
seed: 469008468
initial: {airspeed_mps: 28.880448425987364, altitude_m: 526.1304440984686}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
environment:
  turbulence: {severity: moderate}
  wind_ned_mps: [0.007985742086534131, -3.229911722385343, 0.0]
  gusts:
  - start_s: 32.97023971633643
    rise_s: 1.0
    hold_s: 1.0
    fall_s: 1.0
    magnitude_mps: 2.774487947397572
    direction_ned: [0.33982985694953194, 0.39565677599407034, -0.7623022532919908]
autopilot:
  reconfigure: true
  schedule:
  - {at_s: 30, roll_deg: 7.744908742123307}
  - {at_s: 55, roll_deg: 0, airspeed_mps: 49.022500944704305}
  - {at_s: 75, altitude_m: 1171.567012538534}
fdd: {preset: robust}
faults:
- {surface: aileron, kind: floating, start_s: 37.66506124453956, end_s: 120, amplitude_deg: 8}
report: {skip_initial_s: 10, clear_grace_s: 2}
