# Tune the UKF's noise levels of the commissioning demo on the model cosim identify found, over 4 encoder
# zero offsets spread over one 12-bit code:
#   cosim tune scenarios/tune_commissioning.yaml --overlay results/commissioning/identified.yaml --trials 20
# best.yaml then holds the identified model and the best noise levels: cosim run ... --overlay best.yaml
base: commissioning_demo.yaml
evaluate:
  grid:
    sensors.zero_offset_rad: [0.0, 3.835e-4, 7.6699e-4, 1.15049e-3]
space:
  controller.estimator.ukf.process_std: {log_uniform: [0.1, 1.0]}
  controller.estimator.ukf.disturbance_std: {log_uniform: [2.0e-4, 2.0e-3]}
objective: worst_margin
sampler: tpe
seed: 0
