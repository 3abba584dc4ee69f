# Tune the UKF's noise levels of mpc_ukf_switched_12bit over 8 encoder zero offsets spread evenly over
# one 12-bit code (2 pi / 4096 = 1.534 mrad): the specs must hold wherever the set point falls in a code.
# cosim tune scenarios/tune_ukf_12bit.yaml --trials 20
base: mpc_ukf_switched_12bit.yaml
set: {duration: 3.0, controller.estimator.ukf.update_rate: controller, controller.estimator.ukf.measurement: point,
      controller.estimator.ukf.friction: sigmoid, controller.mpc.Q_arm: [0, 0]}  # the paper's filter
evaluate:
  grid:
    sensors.zero_offset_rad: [0.0, 1.9175e-4, 3.835e-4, 5.7524e-4, 7.6699e-4, 9.5874e-4, 1.15049e-3, 1.34223e-3]
space:
  controller.estimator.ukf.process_std: {log_uniform: [0.03, 3.0]}
  controller.estimator.ukf.r_scale: {log_uniform: [0.3, 30.0]}
  controller.estimator.ukf.disturbance_std: {log_uniform: [5.0e-5, 5.0e-3]}
objective: worst_margin
sampler: tpe
seed: 0
