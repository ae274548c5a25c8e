# The FDD in steady wind: 0, 5, 10 and 15 m/s from eight directions (north-east-down:
# the air's velocity over the ground), crossed with the fault kinds and fault-free flights.
name: wind
base: ../environment_base.yaml
runs: 60
seed: 92
vary:
  environment.wind_ned_mps:
    choice:
      - [0.0, 0.0, 0.0]
      - [5.0, 0.0, 0.0]
      - [3.536, 3.536, 0.0]
      - [0.0, 5.0, 0.0]
      - [-3.536, 3.536, 0.0]
      - [-5.0, 0.0, 0.0]
      - [-3.536, -3.536, 0.0]
      - [-0.0, -5.0, 0.0]
      - [3.536, -3.536, 0.0]
      - [10.0, 0.0, 0.0]
      - [7.071, 7.071, 0.0]
      - [0.0, 10.0, 0.0]
      - [-7.071, 7.071, 0.0]
      - [-10.0, 0.0, 0.0]
      - [-7.071, -7.071, 0.0]
      - [-0.0, -10.0, 0.0]
      - [7.071, -7.071, 0.0]
      - [15.0, 0.0, 0.0]
      - [10.607, 10.607, 0.0]
      - [0.0, 15.0, 0.0]
      - [-10.607, 10.607, 0.0]
      - [-15.0, 0.0, 0.0]
      - [-10.607, -10.607, 0.0]
      - [-0.0, -15.0, 0.0]
      - [10.607, -10.607, 0.0]
  faults:
    choice:
      - [{surface: aileron, kind: lock_in_place, start_s: 60, end_s: 90, position_deg: 3}]
      - [{surface: elevator, kind: floating, start_s: 60, end_s: 90, amplitude_deg: 4}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 90, position_deg: 0}]
      - []
      - []
  faults.0.start_s: {uniform: [40, 80]}
