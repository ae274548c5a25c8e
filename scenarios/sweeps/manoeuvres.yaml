# The FDD while manoeuvring: turns to 30 deg bank either way, climbs and descents of 40 m,
# speed changes of +10 and -5 m/s (40-80 s), crossed with faults and fault-free flights.
name: manoeuvres
base: ../environment_base.yaml
runs: 60
seed: 93
vary:
  autopilot.schedule:
    choice:
      - [{at_s: 40, roll_deg: 30}, {at_s: 80, roll_deg: 0}]
      - [{at_s: 40, roll_deg: -30}, {at_s: 80, roll_deg: 0}]
      - [{at_s: 40, altitude_m: 340}]
      - [{at_s: 40, altitude_m: 260}]
      - [{at_s: 40, airspeed_mps: 40}]
      - [{at_s: 40, airspeed_mps: 25}]
  faults:
    choice:
      - [{surface: aileron, kind: lock_in_place, start_s: 60, end_s: 90, position_deg: 3}]
      - [{surface: elevator, kind: lock_in_place, start_s: 60, end_s: 90, position_deg: 0}]
      - [{surface: aileron, kind: floating, start_s: 60, end_s: 90, amplitude_deg: 5}]
      - []
      - []
  faults.0.start_s: {uniform: [30, 90]}
