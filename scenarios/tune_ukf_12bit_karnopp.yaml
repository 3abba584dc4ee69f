# Tune the bundled mpc_ukf_switched_12bit (Karnopp friction, encoder-rate interval updates, Q_arm) over
# 8 encoder offsets at the midpoints between offset_sweep_12bit.yaml's grid, each with the nominal, an empty and
# a full gripper (24 runs per trial); offset_sweep_12bit.yaml and payload_sweep.yaml are the held-out check.
#   cosim tune scenarios/tune_ukf_12bit_karnopp.yaml --trials 24
base: mpc_ukf_switched_12bit.yaml
evaluate:
  variants:
    nominal: {}
    empty: {plant: {parameters: {M_L: 0.0}}}
    full: {plant: {parameters: {M_L: 0.3}}}
  grid:
    sensors.zero_offset_rad: [9.58738e-05, 2.87621e-04, 4.79369e-04, 6.71117e-04, 8.62864e-04, 1.05461e-03, 1.24636e-03, 1.43811e-03]
space:
  controller.estimator.ukf.process_std: {log_uniform: [0.1, 1.0]}
  controller.estimator.ukf.disturbance_std: {log_uniform: [2.0e-4, 2.0e-3]}
  controller.mpc.Q_arm.0: {log_uniform: [10.0, 200.0]}
  controller.mpc.Q_arm.1: {log_uniform: [10.0, 200.0]}
objective: worst_margin
sampler: tpe
seed: 0
