# Fault-free flight at the paper's noise, 150 s: any confirmed declaration is a false alarm.
name: no_fault
duration_s: 150
seed: 3
initial: {airspeed_mps: 30, altitude_m: 300}
sensors:
  noise_std: {velocity_mps: 0.02, angle_deg: 0.02, rate_dps: 0.02}
report: {skip_initial_s: 10}
