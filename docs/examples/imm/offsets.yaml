# The IMM of held and free motors on the 12-bit offset sweep (16 encoder zero offsets over a code, nominal
# friction), beside the bundled filter and the switched LTI, and with the standstill dither.
#   cosim sweep docs/examples/imm/offsets.yaml --out results/imm_offsets --workers 2
base: ../../../scenarios/mpc_ukf_switched_12bit.yaml
variants:
  ukf: {}
  imm:
    controller.estimator.ukf: {friction: karnopp_imm}
  imm_dither:
    controller.estimator.ukf: {friction: karnopp_imm}
    controller.mpc: {dither_V: 0.25}
  lti: {base: ../../../scenarios/lti_switched_12bit.yaml}
grid:
  sensors.zero_offset_rad: [0.000000e+00, 9.587380e-05, 1.917476e-04, 2.876214e-04, 3.834952e-04, 4.793690e-04, 5.752428e-04, 6.711166e-04, 7.669904e-04, 8.628642e-04, 9.587380e-04, 1.054612e-03, 1.150486e-03, 1.246359e-03, 1.342233e-03, 1.438107e-03]
