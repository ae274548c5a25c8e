# Fault-free flights anywhere in the envelope, as a user flies them: 22-55 m/s, 150-1,300 m,
# light or moderate turbulence, a steady wind to 7 m/s a horizontal component, one gust to
# 5 m/s in any direction, a turn to +-30 deg (30-55 s), a speed change (55 s) and a climb or
# descent (75 s); 120 s each. Every confirmed declaration is a false alarm.
name: envelope_fault_free
base: ../envelope_base.yaml
runs: 200
seed: 2026
vary:
  initial.airspeed_mps: {uniform: [22, 55]}
  initial.altitude_m: {uniform: [150, 1300]}
  environment.turbulence.severity: {choice: [light, moderate]}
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
