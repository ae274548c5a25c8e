# The single fault (floats 3-8 deg, locks -4 to +5 deg, a right-aileron hard-over; onset
# 60-90 s, after the commanded turn has ended, held to the end) that takes the aircraft
# nearest to loss with reconfiguration on: the largest pitch angle flown after the onset
# (of the 31 aircraft lost in a first version of envelope_faults.yaml, all after elevator
# locks and floats, 29 left the envelope in pitch, beyond the plant's 45 deg; its median
# flight peaked at 17 deg; trials.csv has flight_lost and flight_peak_bank_deg too).
name: lost_with_reconfiguration
base: ../envelope_faults_base.yaml
seed: 13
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
  faults.0.start_s: {uniform: [60, 90]}
  seed: {int: [0, 1000000]}
objective:
  maximize: flight.peak_pitch_deg
  when_null: 0
keep: 5
