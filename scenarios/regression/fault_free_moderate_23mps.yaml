# Regression: run 116 of scenarios/sweeps/envelope_fault_free.yaml (23.8 m/s, moderate
# turbulence, a turn to 14 deg and a descent): the robust preset before its hardening raised 4
# elevator false alarms here (13.7-23.0 s). tests/test_regression.py checks the scores in
# tests/regression_expected.yaml, after and before (the setting that restores the old preset).
name: fault_free_moderate_23mps
duration_s: 120
seed: 107764522
initial: {airspeed_mps: 23.81765900286661, altitude_m: 1226.72461265596}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
environment:
  turbulence: {severity: moderate}
  wind_ned_mps: [0.16383432609789939, -0.5980757731862401, 0.0]
  gusts:
  - start_s: 36.699857420926186
    rise_s: 1.0
    hold_s: 1.0
    fall_s: 1.0
    magnitude_mps: 0.28753738098688864
    direction_ned: [0.6403880428295747, -0.9959661468002572, 0.5196492935560568]
autopilot:
  schedule:
  - {at_s: 30, roll_deg: 13.711426228785683}
  - {at_s: 55, roll_deg: 0, airspeed_mps: 51.52279309163863}
  - {at_s: 75, altitude_m: 150.05104748400353}
fdd: {preset: robust}
report: {skip_initial_s: 10, clear_grace_s: 2}
