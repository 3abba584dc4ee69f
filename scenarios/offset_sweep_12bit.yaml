# The bundled MPC + UKF at 12 bits wherever the set point falls in an encoder code: 16 encoder
# zero offsets spread evenly over one code (2 pi / 4096 = 1.534 mrad), shared amplifier and not, with the
# switched LTI (the paper's industrial baseline) beside them.
#   cosim sweep scenarios/offset_sweep_12bit.yaml --out results/offset_sweep_12bit
variants:
  mpc_ukf_switched_12bit: {base: mpc_ukf_switched_12bit.yaml}
  mpc_ukf_12bit: {base: mpc_ukf_12bit.yaml}
  lti_switched_12bit: {base: lti_switched_12bit.yaml}
grid:
  sensors.zero_offset_rad: [0.000000e+00, 9.587380e-05, 1.917476e-04, 2.876214e-04, 3.834952e-04, 4.793690e-04, 5.752428e-04, 6.711166e-04, 7.669904e-04, 8.628642e-04, 9.587380e-04, 1.054612e-03, 1.150486e-03, 1.246359e-03, 1.342233e-03, 1.438107e-03]
