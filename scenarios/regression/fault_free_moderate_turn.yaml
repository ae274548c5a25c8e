# Regression: run 2 of scenarios/sweeps/envelope_fault_free.yaml (26.4 m/s, moderate
# turbulence, a turn to 28 deg): an elevator false alarm at 10.6 s before the hardening.
name: fault_free_moderate_turn
duration_s: 120
seed: 1818751028
initial: {airspeed_mps: 26.37577807683634, altitude_m: 594.9917145200914}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
environment:
  turbulence: {severity: moderate}
  wind_ned_mps: [0.9257730748130522, -1.545227502890194, 0.0]
  gusts:
  - start_s: 37.77080612298806
    rise_s: 1.0
    hold_s: 1.0
    fall_s: 1.0
    magnitude_mps: 3.3313789523187824
    direction_ned: [-0.21583164310438785, -0.6090407168755947, -0.3786677882380629]
autopilot:
  schedule:
  - {at_s: 30, roll_deg: 28.0520281678237}
  - {at_s: 55, roll_deg: 0, airspeed_mps: 45.48759650749135}
  - {at_s: 75, altitude_m: 156.38446425323812}
fdd: {preset: robust}
report: {skip_initial_s: 10, clear_grace_s: 2}
