# The 16-bit offset-and-payload sweep with the payload estimated online, the UKF against the IMM of held and
# free motors, each also with a 0.03 V standstill dither: 32 encoder zero offsets over one code x payloads 0.15, 0 and 0.3 kg (the model told 0.15 kg).
#   cosim sweep docs/examples/imm/payload_16bit.yaml --out results/imm_payload_16bit --workers 2
base: ../../../scenarios/mpc_ukf_switched_16bit.yaml
variants:
  ukf:
    controller.estimator.ukf: &ukf {estimate_payload: true, payload_walk_std: 0.005, payload_init_std: 0.15}
  imm:
    controller.estimator.ukf: &imm {friction: karnopp_imm, estimate_payload: true, payload_walk_std: 0.005,
                                    payload_init_std: 0.15}
  # each with a small standstill dither (at 16 bits a code moves the load by half a micrometre)
  ukf_dither:
    controller.estimator.ukf: *ukf
    controller.mpc.dither_V: 0.03
  imm_dither:
    controller.estimator.ukf: *imm
    controller.mpc.dither_V: 0.03
grid:
  plant.parameters.M_L: [0.15, 0.0, 0.3]
  sensors.zero_offset_rad: [0.000000e+00, 2.996100e-06, 5.992100e-06, 8.988200e-06, 1.198420e-05, 1.498030e-05, 1.797630e-05, 2.097240e-05, 2.396840e-05, 2.696450e-05, 2.996060e-05, 3.295660e-05, 3.595270e-05, 3.894870e-05, 4.194480e-05, 4.494080e-05, 4.793690e-05, 5.093300e-05, 5.392900e-05, 5.692510e-05, 5.992110e-05, 6.291720e-05, 6.591320e-05, 6.890930e-05, 7.190530e-05, 7.490140e-05, 7.789750e-05, 8.089350e-05, 8.388960e-05, 8.688560e-05, 8.988170e-05, 9.287770e-05]
