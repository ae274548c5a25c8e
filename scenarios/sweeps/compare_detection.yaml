# detection_stats with every detector on each flight: fault kind, surface and size drawn per
# run, onset uniform, one run in five fault-free, 150 s.
name: compare_detection
base: ../compare_floating_aileron.yaml
runs: 100
seed: 11
vary:
  faults:
    choice:
      - [{surface: aileron, kind: floating, start_s: 60, end_s: 130, amplitude_deg: 3}]
      - [{surface: aileron, kind: floating, start_s: 60, end_s: 130, amplitude_deg: 7}]
      - [{surface: aileron, kind: lock_in_place, start_s: 60, end_s: 130, position_deg: 3}]
      - [{surface: elevator, kind: floating, start_s: 60, end_s: 130, amplitude_deg: 4}]
      - [{surface: elevator, kind: floating, start_s: 60, end_s: 130, amplitude_deg: 8}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 130, position_deg: 0}]
      - [{surface: right_aileron, kind: hard_over, start_s: 60, end_s: 130}]
      - [{surface: elevator, kind: loss_of_effectiveness, start_s: 60, end_s: 130, effectiveness: 0.3}]
      - []
      - []
  faults.0.start_s: {uniform: [20, 100]}
capacity_threshold_db: -13.97
