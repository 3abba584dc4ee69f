# The bundled 12-bit MPC + UKF with the standstill dither at 0.25 V on the offsets and payloads of
# docs/examples/mpc_vs_lti_12bit/held_out.yaml (16 offsets a quarter of a step off the offset sweep's x payloads 0,
# 0.15 and 0.3 kg, the model told 0.15 kg); that file runs the same plants without it.
#   cosim sweep docs/examples/dither/further.yaml --out results/dither_further --workers 2
variants:
  dither:
    base: ../../../scenarios/mpc_ukf_switched_12bit.yaml
    controller.mpc.dither_V: 0.25
grid:
  plant.parameters.M_L:
  - 0.0
  - 0.15
  - 0.3
  sensors.zero_offset_rad:
  - 2.396845e-05
  - 0.0001198422
  - 0.000215716
  - 0.0003115898
  - 0.0004074636
  - 0.0005033374
  - 0.0005992112
  - 0.000695085
  - 0.0007909588
  - 0.0008868326
  - 0.0009827064
  - 0.00107858
  - 0.001174454
  - 0.001270328
  - 0.001366202
  - 0.001462075
