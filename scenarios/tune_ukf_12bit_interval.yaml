# Tune mpc_ukf_switched_12bit with encoder-rate interval updates over 8 encoder zero offsets spread evenly
# over one 12-bit code: the specs must hold wherever the set point falls in a code.
#   cosim tune scenarios/tune_ukf_12bit_interval.yaml --trials 48
# Measured: best trial 45 (process_std 0.038, disturbance_std 4.0e-4, R = [2.4e-5, 1.2e-5]) holds 6 of the
# 8 offsets, worst window error 10.6 um (objective 1.06); no trial holds all 8.
base: mpc_ukf_switched_12bit.yaml
set:
  duration: 3.0
  controller.estimator.ukf.update_rate: encoder
  controller.estimator.ukf.measurement: interval
  controller.estimator.ukf.friction: sigmoid  # the paper's filter
  controller.mpc.Q_arm: [0, 0]
evaluate:
  grid:
    sensors.zero_offset_rad: [0.0, 1.9175e-4, 3.835e-4, 5.7524e-4, 7.6699e-4, 9.5874e-4, 1.15049e-3, 1.34223e-3]
space:
  controller.estimator.ukf.process_std: {log_uniform: [0.03, 3.0]}
  controller.estimator.ukf.disturbance_std: {log_uniform: [5.0e-5, 5.0e-3]}
  controller.mpc.R.0: {log_uniform: [7.0e-6, 7.0e-4]}
  controller.mpc.R.1: {log_uniform: [8.0e-6, 8.0e-4]}
objective: worst_margin
sampler: tpe
seed: 0
