# Refine the 16-bit tuning around tune_ukf_16bit_arm.yaml's best, scoring 16 offsets per trial (the window
# limits set to 1 um), for a margin that survives rounding.
#   cosim tune scenarios/tune_ukf_16bit_refine.yaml --trials 24
base: mpc_ukf_switched_16bit.yaml
set:
  specs.1.max: 1.0e-6
  specs.2.max: 1.0e-6
evaluate:
  grid:
    sensors.zero_offset_rad: [0.00000e+00, 5.99211e-06, 1.19842e-05, 1.79763e-05, 2.39684e-05, 2.99606e-05, 3.59527e-05, 4.19448e-05, 4.79369e-05, 5.39290e-05, 5.99211e-05, 6.59132e-05, 7.19053e-05, 7.78975e-05, 8.38896e-05, 8.98817e-05]
space:
  controller.estimator.ukf.process_std: {log_uniform: [0.02, 0.1]}
  controller.estimator.ukf.arm_process_std: {log_uniform: [5.0e-5, 5.0e-4]}
  controller.estimator.ukf.disturbance_std: {log_uniform: [3.0e-4, 2.0e-3]}
  controller.mpc.Q_arm.0: {log_uniform: [25.0, 150.0]}
  controller.mpc.Q_arm.1: {log_uniform: [25.0, 150.0]}
objective: worst_margin
sampler: tpe
seed: 2
