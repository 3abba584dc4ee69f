# The same three controllers on 16 offsets a quarter of a step past the offset sweep's, with an empty, the
# nominal and a full gripper (144 runs): neither the tuning nor the choice between its two best trials saw them.
#   cosim sweep docs/examples/mpc_vs_lti_12bit/held_out.yaml --out results/mpc_vs_lti_12bit_held_out --workers 2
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
  plant.parameters.M_L: [0.0, 0.15, 0.3]
  sensors.zero_offset_rad: [2.396845e-05, 1.198422e-04, 2.157160e-04, 3.115898e-04, 4.074636e-04, 5.033374e-04, 5.992112e-04, 6.950850e-04, 7.909588e-04, 8.868326e-04, 9.827064e-04, 1.078580e-03, 1.174454e-03, 1.270328e-03, 1.366202e-03, 1.462075e-03]
