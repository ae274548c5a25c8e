# One aileron or elevator fault held to the end (floats 3-8 deg, locks -4 to +5 deg, a
# right-aileron hard-over; onset 25-90 s), reconfiguration on, anywhere in the envelope:
# 22-55 m/s, 150-1,300 m, still air or light or moderate turbulence, a steady wind to 7 m/s
# a horizontal component, one gust to 5 m/s in any direction, a turn to +-30 deg (30-55 s),
# a speed change (55 s) and a climb or descent (75 s); 120 s each. Base:
# envelope_faults_base.yaml.
name: envelope_faults
base: ../envelope_faults_base.yaml
runs: 200
seed: 2027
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
