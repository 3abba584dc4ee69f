# The 16-bit offset-and-payload sweep (32 encoder offsets x payloads 0.15, 0 and 0.3 kg, the payload estimated
# by the filter) without and with the standstill dither at 0.05, 0.1 and 0.25 V (docs/controllers.md).
#   cosim sweep docs/examples/dither/payload_16bit.yaml --out results/dither_payload_16bit --workers 2
base: ../../../scenarios/mpc_ukf_switched_16bit.yaml
variants:
  none:
    controller.estimator.ukf: &id001
      estimate_payload: true
      payload_walk_std: 0.005
      payload_init_std: 0.15
  dither_0.05:
    controller.estimator.ukf: *id001
    controller.mpc.dither_V: 0.05
  dither_0.1:
    controller.estimator.ukf: *id001
    controller.mpc.dither_V: 0.1
  dither_0.25:
    controller.estimator.ukf: *id001
    controller.mpc.dither_V: 0.25
grid:
  plant.parameters.M_L:
  - 0.15
  - 0.0
  - 0.3
  sensors.zero_offset_rad:
  - 0.0
  - 2.9961e-06
  - 5.9921e-06
  - 8.9882e-06
  - 1.19842e-05
  - 1.49803e-05
  - 1.79763e-05
  - 2.09724e-05
  - 2.39684e-05
  - 2.69645e-05
  - 2.99606e-05
  - 3.29566e-05
  - 3.59527e-05
  - 3.89487e-05
  - 4.19448e-05
  - 4.49408e-05
  - 4.79369e-05
  - 5.0933e-05
  - 5.3929e-05
  - 5.69251e-05
  - 5.99211e-05
  - 6.29172e-05
  - 6.59132e-05
  - 6.89093e-05
  - 7.19053e-05
  - 7.49014e-05
  - 7.78975e-05
  - 8.08935e-05
  - 8.38896e-05
  - 8.68856e-05
  - 8.98817e-05
  - 9.28777e-05
