# Tune mpc_ukf_switched_16bit, the arms' process noise included, toward the paper's claim (both window
# errors below 1 um) over 8 encoder zero offsets spread evenly over one 16-bit code; the window specs are
# set to 1 um, so a margin below 1 passes.
#   cosim tune scenarios/tune_ukf_16bit_arm.yaml --trials 32
base: mpc_ukf_switched_16bit.yaml
set:
  specs.1.max: 1.0e-6
  specs.2.max: 1.0e-6
evaluate:
  grid:
    sensors.zero_offset_rad: [0.0000e+00, 1.1984e-05, 2.3968e-05, 3.5953e-05, 4.7937e-05, 5.9921e-05, 7.1905e-05, 8.3890e-05]
space:
  controller.estimator.ukf.process_std: {log_uniform: [0.02, 0.5]}
  controller.estimator.ukf.arm_process_std: {log_uniform: [1.0e-4, 1.0e-2]}
  controller.estimator.ukf.disturbance_std: {log_uniform: [3.0e-4, 5.0e-3]}
  controller.mpc.Q_arm.0: {log_uniform: [20.0, 300.0]}
  controller.mpc.Q_arm.1: {log_uniform: [20.0, 300.0]}
objective: worst_margin
sampler: tpe
seed: 1
