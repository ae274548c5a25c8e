# Twin of reconfiguration_base.yaml without reconfiguration (detection open loop, as the
# paper measures it): the same flights, the autopilot never told of the fault.
name: reconfiguration_off
duration_s: 150
seed: 1
initial: {airspeed_mps: 30, altitude_m: 300}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
faults:
  - {surface: aileron, kind: lock_in_place, start_s: 40, end_s: 150, position_deg: 6}
autopilot: {reconfigure: false}
