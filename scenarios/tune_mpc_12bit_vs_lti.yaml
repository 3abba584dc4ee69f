# The MPC + UKF at 12 bits tuned against the switched LTI: the window limits set to the LTI's worst over the
# offsets half a step between the offset sweep's (4.5 um extended, 10.3 um retracted), scored on 8 of those
# offsets with the nominal, an empty and a full gripper (24 runs per trial); offset_sweep_12bit.yaml (the
# offsets the LTI is compared on) and payload_sweep.yaml are the held-out check.
#   cosim tune scenarios/tune_mpc_12bit_vs_lti.yaml --trials 30
base: mpc_ukf_switched_12bit.yaml
set:
  specs.1.max: 4.5e-6
  specs.2.max: 1.03e-5
evaluate:
  variants:
    nominal: {}
    empty: {plant: {parameters: {M_L: 0.0}}}
    full: {plant: {parameters: {M_L: 0.3}}}
  grid:
    sensors.zero_offset_rad: [9.58738e-05, 2.87621e-04, 4.79369e-04, 6.71117e-04, 8.62864e-04, 1.05461e-03, 1.24636e-03, 1.43811e-03]
space:
  controller.mpc.R.0: {log_uniform: [7.0e-5, 2.0e-3]}
  controller.mpc.R.1: {log_uniform: [8.0e-5, 2.0e-3]}
  controller.mpc.Q_arm.0: {log_uniform: [10.0, 100.0]}
  controller.mpc.Q_arm.1: {log_uniform: [10.0, 100.0]}
  controller.estimator.ukf.arm_process_std: {log_uniform: [3.0e-4, 1.0e-2]}
  controller.estimator.ukf.process_std: {log_uniform: [0.1, 1.0]}
objective: worst_margin
sampler: tpe
seed: 1
