# A second held-out set for the real-air settings (scripts/tune_environment.py), with the
# fault kinds the first lacks (aileron floating, elevator lock) and other speeds, winds and
# manoeuvres; never the reported sweeps. 60 runs x 100 s, a third fault-free.
name: environment_holdout_b
base: ../environment_base.yaml
runs: 60
seed: 5151
vary:
  duration_s: {choice: [100]}
  initial.airspeed_mps: {choice: [28, 32, 40]}
  environment:
    choice:
      - {turbulence: {severity: light}}
      - {turbulence: {severity: moderate}}
      - {turbulence: {severity: moderate}, wind_ned_mps: [-4.0, -6.0, 0.0]}
      - {wind_ned_mps: [0.0, 10.0, 0.0]}
      - {wind_ned_mps: [6.0, 6.0, 0.0], turbulence: {severity: light}}
  autopilot.schedule:
    choice:
      - []
      - [{at_s: 25, roll_deg: -30}, {at_s: 55, roll_deg: 0}]
      - [{at_s: 25, altitude_m: 270}, {at_s: 45, airspeed_mps: 34}]
  faults:
    choice:
      - [{surface: aileron, kind: floating, start_s: 50, end_s: 80, amplitude_deg: 4}]
      - [{surface: elevator, kind: lock_in_place, start_s: 50, end_s: 80, position_deg: 1}]
      - [{surface: aileron, kind: lock_in_place, start_s: 50, end_s: 80}]
      - [{surface: elevator, kind: floating, start_s: 50, end_s: 80, amplitude_deg: 3}]
      - []
      - []
  faults.0.start_s: {uniform: [35, 65]}
