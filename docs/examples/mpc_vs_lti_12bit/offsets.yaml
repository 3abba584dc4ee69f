# The MPC + UKF tuned against the switched LTI, beside the bundled MPC + UKF and the LTI, on the offset sweep's
# 16 encoder zero offsets over one 12-bit code (nominal payload): the offsets the tuning did not score.
#   cosim sweep docs/examples/mpc_vs_lti_12bit/offsets.yaml --out results/mpc_vs_lti_12bit --workers 2
variants:
  bundled: {base: ../../../scenarios/mpc_ukf_switched_12bit.yaml}
  tuned:
    base: ../../../scenarios/mpc_ukf_switched_12bit.yaml
    controller.mpc.R: [1.75e-4, 1.70e-4]
    controller.mpc.Q_arm: [15.1, 22.1]
    controller.estimator.ukf.arm_process_std: 2.51e-3
    controller.estimator.ukf.process_std: 0.145
  lti: {base: ../../../scenarios/lti_switched_12bit.yaml}
grid:
  sensors.zero_offset_rad: [0.000000e+00, 9.587380e-05, 1.917476e-04, 2.876214e-04, 3.834952e-04, 4.793690e-04, 5.752428e-04, 6.711166e-04, 7.669904e-04, 8.628642e-04, 9.587380e-04, 1.054612e-03, 1.150486e-03, 1.246359e-03, 1.342233e-03, 1.438107e-03]
