# Faults held to the end (lock-in-place and floating of either surface within its limits, a
# right-aileron hard-over, an elevator loss of effectiveness), onset 20-60 s, airspeed
# 22-57 m/s, still air or light turbulence, 150 s; reconfiguration on. The _on and _off
# sweeps draw the same flights (same seed and draws; only the base's reconfigure differs).
name: reconfiguration_on
base: ../reconfiguration_base.yaml
runs: 100
seed: 41
vary:
  initial.airspeed_mps: {uniform: [22, 57]}
  environment.turbulence: {choice: [null, {severity: light}]}
  faults:
    choice:
      - [{surface: aileron, kind: lock_in_place, start_s: 40, end_s: 150, position_deg: -10}]
      - [{surface: aileron, kind: lock_in_place, start_s: 40, end_s: 150, position_deg: -5}]
      - [{surface: aileron, kind: lock_in_place, start_s: 40, end_s: 150, position_deg: 3}]
      - [{surface: aileron, kind: lock_in_place, start_s: 40, end_s: 150, position_deg: 6}]
      - [{surface: aileron, kind: lock_in_place, start_s: 40, end_s: 150, position_deg: 12}]
      - [{surface: aileron, kind: floating, start_s: 40, end_s: 150, amplitude_deg: 7}]
      - [{surface: aileron, kind: floating, start_s: 40, end_s: 150, amplitude_deg: 12}]
      - [{surface: elevator, kind: lock_in_place, start_s: 40, end_s: 150, position_deg: -4}]
      - [{surface: elevator, kind: lock_in_place, start_s: 40, end_s: 150, position_deg: 0}]
      - [{surface: elevator, kind: lock_in_place, start_s: 40, end_s: 150, position_deg: 4}]
      - [{surface: elevator, kind: lock_in_place, start_s: 40, end_s: 150}]
      - [{surface: elevator, kind: floating, start_s: 40, end_s: 150, amplitude_deg: 4}]
      - [{surface: elevator, kind: floating, start_s: 40, end_s: 150, amplitude_deg: 8}]
      - [{surface: right_aileron, kind: hard_over, start_s: 40, end_s: 150}]
      - [{surface: elevator, kind: loss_of_effectiveness, start_s: 40, end_s: 150, effectiveness: 0.3}]
  faults.0.start_s: {uniform: [20, 60]}
