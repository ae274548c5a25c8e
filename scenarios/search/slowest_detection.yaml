# The slowest detection of a fault the method claims to detect (aileron and elevator floats
# of 3-8 deg, locks 2 deg and more from neutral, a right-aileron hard-over; onset 25-90 s,
# held to the end) anywhere in the envelope: the delay to the first declaration naming the
# fault's surface. A fault never named (missed, or only another surface declared) counts
# 100 s, worse than any delay this flight can show (the fault lasts at most 95 s).
name: slowest_detection
base: ../envelope_faults_base.yaml
seed: 12
trials: 40
space:
  initial.airspeed_mps: {uniform: [22, 55]}
  initial.altitude_m: {uniform: [150, 1300]}
  environment.turbulence.severity: {choice: [light, moderate]}
  environment.wind_ned_mps.0: {uniform: [-7, 7]}
  environment.wind_ned_mps.1: {uniform: [-7, 7]}
  environment.gusts.0.magnitude_mps: {uniform: [0.1, 5]}
  environment.gusts.0.start_s: {uniform: [15, 110]}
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
      - [{surface: aileron, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: 2}]
      - [{surface: aileron, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: 5}]
      - [{surface: elevator, kind: floating, start_s: 60, end_s: 120, amplitude_deg: 3}]
      - [{surface: elevator, kind: floating, start_s: 60, end_s: 120, amplitude_deg: 5}]
      - [{surface: elevator, kind: floating, start_s: 60, end_s: 120, amplitude_deg: 8}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: -4}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: -2}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: 2}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 120, position_deg: 5}]
      - [{surface: right_aileron, kind: hard_over, start_s: 60, end_s: 120}]
  faults.0.start_s: {uniform: [25, 90]}
  seed: {int: [0, 1000000]}
objective:
  maximize: faults.0.detection_delay_s
  when_null: 100
keep: 5
