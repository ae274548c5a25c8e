# The paper's noise study (elevator) with every detector on each flight (side by side, one
# scoring): 100 runs x 150 s, sensor noise rising from run to run.
name: compare_noise_elevator
base: ../compare_floating_elevator.yaml
runs: 100
seed: 7
vary:
  sensors.noise_std.velocity_mps: {linspace: [0.0, 0.6]}
  sensors.noise_std.angle_deg: {linspace: [0.0, 0.5]}
  sensors.noise_std.rate_dps: {linspace: [0.0, 0.5]}
  faults.0.start_s: {uniform: [20, 100]}
capacity_threshold_db: -13.97
