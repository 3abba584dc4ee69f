# The 16-bit filter with the payload as one of its states, tuned on the whole offset-and-payload set:
# 32 encoder zero offsets over one code x payloads 0.15, 0 and 0.3 kg (the model told 0.15 kg), the window
# limits set to 1 um. Each trial is 96 runs.
#   cosim tune scenarios/tune_ukf_16bit_payload.yaml --trials 24
base: mpc_ukf_switched_16bit.yaml
set:
  specs.1.max: 1.0e-6
  specs.2.max: 1.0e-6
  controller.estimator.ukf.estimate_payload: true
  controller.estimator.ukf.payload_init_std: 0.15
evaluate:
  grid:
    plant.parameters.M_L: [0.15, 0.0, 0.3]
    sensors.zero_offset_rad: [0.000000e+00, 2.996100e-06, 5.992100e-06, 8.988200e-06, 1.198420e-05, 1.498030e-05, 1.797630e-05, 2.097240e-05, 2.396840e-05, 2.696450e-05, 2.996060e-05, 3.295660e-05, 3.595270e-05, 3.894870e-05, 4.194480e-05, 4.494080e-05, 4.793690e-05, 5.093300e-05, 5.392900e-05, 5.692510e-05, 5.992110e-05, 6.291720e-05, 6.591320e-05, 6.890930e-05, 7.190530e-05, 7.490140e-05, 7.789750e-05, 8.089350e-05, 8.388960e-05, 8.688560e-05, 8.988170e-05, 9.287770e-05]
space:
  controller.estimator.ukf.process_std: {log_uniform: [0.02, 0.1]}
  controller.estimator.ukf.arm_process_std: {log_uniform: [2.0e-5, 3.0e-4]}
  controller.estimator.ukf.disturbance_std: {log_uniform: [3.0e-4, 2.0e-3]}
  controller.estimator.ukf.payload_walk_std: {log_uniform: [1.0e-3, 2.0e-2]}
  controller.mpc.Q_arm.0: {log_uniform: [20.0, 150.0]}
  controller.mpc.Q_arm.1: {log_uniform: [20.0, 150.0]}
objective: worst_margin
sampler: tpe
seed: 3
