# Tune the switched LTI's integrator and loop gain over 4 encoder zero offsets spread over one 12-bit code:
# a quick study (8 trials x 4 runs of 3 s, about a minute on 2 cores).
#   cosim tune scenarios/tune_lti_12bit.yaml --trials 8 --out results/tune_lti
base: lti_switched_12bit.yaml
evaluate:
  grid:
    sensors.zero_offset_rad: [0.0, 3.835e-4, 7.6699e-4, 1.15049e-3]
space:
  controller.lti.integrator_hz: {log_uniform: [0.5, 10.0]}
  controller.lti.gain_scale: {uniform: [0.7, 1.3]}
objective: worst_margin
sampler: tpe
seed: 0
