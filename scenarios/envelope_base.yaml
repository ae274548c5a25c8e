# Base of the envelope sweeps and searches: 120 s anywhere in the envelope. Every field a
# sweep or search varies is present here (a gust, a turn, a speed change and a climb), so the
# dotted paths exist; the values are placeholders the sweep or search draws.
name: envelope_base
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
  schedule:
    - {at_s: 30, roll_deg: 20}
    - {at_s: 55, roll_deg: 0, airspeed_mps: 30}
    - {at_s: 75, altitude_m: 300}
fdd: {preset: robust}
report: {skip_initial_s: 10, clear_grace_s: 2}
