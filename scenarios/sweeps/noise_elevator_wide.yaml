# The paper's noise study for the elevator (section 5.2) over a wider ramp: R held at the paper's
# nominal noise (the base's fdd.assumed_noise_std) while the true noise rises to 7.5x the
# shipped noise_elevator.yaml ramp, to find where our capacity factor crosses -13.97 dB.
name: noise_elevator_wide
base: ../paper_floating_elevator.yaml
runs: 100
seed: 7
vary:
  sensors.noise_std.velocity_mps: {linspace: [0.0, 4.5]}
  sensors.noise_std.angle_deg: {linspace: [0.0, 3.75]}
  sensors.noise_std.rate_dps: {linspace: [0.0, 3.75]}
  faults.0.start_s: {uniform: [20, 100]}
capacity_threshold_db: -13.97
