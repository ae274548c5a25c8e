# A held-out set for choosing how the estimator handles wind, turbulence and manoeuvres
# (scripts/tune_environment.py): other speeds, seeds and conditions than the reported
# turbulence, wind and manoeuvre sweeps; 48 runs x 100 s, a third fault-free.
name: environment_holdout
base: ../environment_base.yaml
runs: 48
seed: 4242
vary:
  duration_s: {choice: [100]}
  initial.airspeed_mps: {choice: [25, 35, 45]}
  environment:
    choice:
      - {}
      - {turbulence: {severity: light}}
      - {turbulence: {severity: moderate}}
      - {wind_ned_mps: [-7.0, 4.0, 0.0]}
      - {wind_ned_mps: [3.0, -9.0, 0.0], turbulence: {severity: light}}
  autopilot.schedule:
    choice:
      - []
      - [{at_s: 30, roll_deg: 25}, {at_s: 60, roll_deg: 0}]
      - [{at_s: 30, altitude_m: 330}]
  faults:
    choice:
      - [{surface: aileron, kind: lock_in_place, start_s: 50, end_s: 80, position_deg: -2}]
      - [{surface: elevator, kind: floating, start_s: 50, end_s: 80, amplitude_deg: 5}]
      - []
  faults.0.start_s: {uniform: [35, 65]}
