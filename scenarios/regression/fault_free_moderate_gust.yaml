# Regression: run 56 of scenarios/sweeps/envelope_fault_free.yaml (28.3 m/s, moderate
# turbulence, a 4.1 m/s gust at 36 s): an elevator false alarm at 37.2 s before the hardening.
name: fault_free_moderate_gust
duration_s: 120
seed: 3556649423
initial: {airspeed_mps: 28.316481337900157, altitude_m: 386.4439777827811}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
environment:
  turbulence: {severity: moderate}
  wind_ned_mps: [-2.7201277812511533, 3.749718748588803, 0.0]
  gusts:
  - start_s: 36.491373929678474
    rise_s: 1.0
    hold_s: 1.0
    fall_s: 1.0
    magnitude_mps: 4.101920930853951
    direction_ned: [-0.07488272679454377, -0.3097862184553357, -0.8407476154248217]
autopilot:
  schedule:
  - {at_s: 30, roll_deg: 0.6905273331150781}
  - {at_s: 55, roll_deg: 0, airspeed_mps: 28.012210839667357}
  - {at_s: 75, altitude_m: 435.1537192803374}
fdd: {preset: robust}
report: {skip_initial_s: 10, clear_grace_s: 2}
