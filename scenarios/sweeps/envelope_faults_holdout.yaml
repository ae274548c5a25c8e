# Held out: envelope_faults.yaml with another seed. The hardening of the robust preset was chosen
# on envelope_faults.yaml; these flights judge it and were never used to choose anything.
name: envelope_faults_holdout
base: ../envelope_faults_base.yaml
runs: 200
seed: 3032
vary:
  initial.airspeed_mps: {uniform: [22, 55]}
  initial.altitude_m: {uniform: [150, 1300]}
  environment.turbulence: {choice: [null, {severity: light}, {severity: moderate}]}
  environment.wind_ned_mps.0: {uniform: [-7, 7]}
  environment.wind_ned_mps.1: {uniform: [-7, 7]}
  environment.gusts.0.magnitude_mps: {uniform: [0.1, 5]}
  environment.gusts.0.start_s: {uniform: [15, 110]}
  environment.gusts.0.direction_ned.0: {uniform: [-1, 1]}
  environment.gusts.0.direction_ned.1: {uniform: [-1, 1]}
  environment.gusts.0.direction_ned.2: {uniform: [-1, 1]}
  autopilot.schedule.0.roll_deg: {uniform: [-30, 30]}
  autopilot.schedule.1.airspeed_mps: {uniform: [22, 55]}
  autopilot.schedule.2.altitude_m: {uniform: [150, 1300]}
  faults:
    choice:
      - [{surface: aileron, kind: floating, start_s: 60, end_s: 120, amplitude_deg: 3}]
      - [{surface: aileron, kind: floating, start_s: 60, end_s: 120, amplitude_deg: 5}]
      - [{surface: aileron, kind: floating, start_s: 60, end_s: 120, amplitude_deg: 8}]
      - [{surface: aileron, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: -4}]
      - [{surface: aileron, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: -2}]
      - [{surface: aileron, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: 0}]
      - [{surface: aileron, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: 2}]
      - [{surface: aileron, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: 5}]
      - [{surface: elevator, kind: floating, start_s: 60, end_s: 120, amplitude_deg: 3}]
      - [{surface: elevator, kind: floating, start_s: 60, end_s: 120, amplitude_deg: 5}]
      - [{surface: elevator, kind: floating, start_s: 60, end_s: 120, amplitude_deg: 8}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: -4}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: -2}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: 0}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: 2}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: 5}]
      - [{surface: right_aileron, kind: hard_over, start_s: 60, end_s: 120}]
  faults.0.start_s: {uniform: [25, 90]}
