# A held-out set for choosing the bank's defaults (scripts/tune_bank.py): other speeds,
# onsets, sizes and kinds than the paper scenarios, 40 runs x 120 s, a share fault-free.
name: tuning_holdout
base: ../paper_floating_aileron.yaml
runs: 40
seed: 2024
vary:
  duration_s: {choice: [120]}
  initial.airspeed_mps: {choice: [25, 35, 45]}
  faults:
    choice:
      - [{surface: aileron, kind: floating, start_s: 40, end_s: 80, amplitude_deg: 5}]
      - [{surface: aileron, kind: lock_in_place, start_s: 40, end_s: 80, position_deg: -2}]
      - [{surface: elevator, kind: floating, start_s: 40, end_s: 80, amplitude_deg: 6}]
      - [{surface: elevator, kind: lock_in_place, start_s: 40, end_s: 80, position_deg: 4}]
      - []
  faults.0.start_s: {uniform: [30, 70]}
