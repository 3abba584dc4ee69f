# The MPC + UKF at 12 bits tuned against the switched LTI: an overlay of mpc_ukf_switched_12bit.yaml, one of the
# two best trials of `cosim tune scenarios/tune_mpc_12bit_vs_lti.yaml --trials 30` (rounded to three digits).
#   cosim run scenarios/mpc_ukf_switched_12bit.yaml --overlay docs/examples/mpc_vs_lti_12bit/tuned.yaml
controller.mpc.R: [1.75e-4, 1.70e-4]        # twice the bundled on motor 1: smaller steps of the command
controller.mpc.Q_arm: [15.1, 22.1]           # a third to a half of the bundled [50, 50]
controller.estimator.ukf.arm_process_std: 2.51e-3
controller.estimator.ukf.process_std: 0.145  # half the bundled 0.3: a smoother motor estimate
