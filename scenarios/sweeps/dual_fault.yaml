# Both surfaces faulty at once: an aileron fault from 40 s and an elevator fault beginning at
# a drawn time while it lasts (overlaps of 5 to 30 s), beside single faults of either surface
# and fault-free flights (one run in six each), 120 s. The primary carries the fourth
# hypothesis; `three_modes` is the same bank without it, on the same flights.
name: dual_fault
base: ../dual_fault.yaml
runs: 60
seed: 21
vary:
  faults:
    choice:
      - [{surface: aileron, kind: lock_in_place, start_s: 40, end_s: 70, position_deg: 2},
         {surface: elevator, kind: floating, start_s: 55, end_s: 85, amplitude_deg: 4}]
      - [{surface: aileron, kind: floating, start_s: 40, end_s: 70, amplitude_deg: 5},
         {surface: elevator, kind: lock_in_place, start_s: 55, end_s: 85}]
      - [{surface: aileron, kind: lock_in_place, start_s: 40, end_s: 70},
         {surface: elevator, kind: floating, start_s: 55, end_s: 85, amplitude_deg: 6}]
      - [{surface: aileron, kind: lock_in_place, start_s: 40, end_s: 70, position_deg: 3}]
      - [{surface: elevator, kind: floating, start_s: 40, end_s: 70, amplitude_deg: 4}]
      - []
  faults.1.start_s: {uniform: [42, 65]}
