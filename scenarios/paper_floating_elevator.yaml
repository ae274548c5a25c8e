# Base of the paper's noise study (section 5.2): elevator floating +-4 deg, 150 s.
name: paper_floating_elevator
duration_s: 150
seed: 1
initial: {airspeed_mps: 30, altitude_m: 300}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
faults:
  - {surface: elevator, kind: floating, start_s: 60, end_s: 130, amplitude_deg: 4}
