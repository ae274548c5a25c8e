# The FDD in turbulence: none, light, moderate and severe MIL-F-8785C (Dryden) turbulence,
# crossed with the fault kinds and fault-free flights (one in three), onset 40-80 s.
name: turbulence
base: ../environment_base.yaml
runs: 80
seed: 91
vary:
  environment.turbulence:
    choice: [null, {severity: light}, {severity: moderate}, {severity: severe}]
  faults:
    choice:
      - [{surface: aileron, kind: lock_in_place, start_s: 60, end_s: 90, position_deg: 3}]
      - [{surface: aileron, kind: floating, start_s: 60, end_s: 90, amplitude_deg: 5}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 90, position_deg: 0}]
      - [{surface: elevator, kind: floating, start_s: 60, end_s: 90, amplitude_deg: 4}]
      - []
      - []
  faults.0.start_s: {uniform: [40, 80]}
