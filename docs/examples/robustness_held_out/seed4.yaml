# The robustness distribution at seed 4 (the bundled sweep's is 1), crossed with three encoder zero offsets
# (0, 1/3 and 2/3 of a 12-bit code): each plant identified first, then the MPC + UKF with the friction levels
# tracked from the identified values, with the bundled weights (with and without a standstill dither, with the
# UKF or the IMM of held and free motors) and with those tuned against the LTI.
#   cosim sweep docs/examples/robustness_held_out/seed4.yaml --out results/robustness_seed4 --workers 2
variants:
  identified_friction:
    base: ../../../scenarios/mpc_ukf_switched_12bit.yaml
    controller: {model: {identify: true},
                 estimator: {ukf: {estimate_friction: true, friction_init_std: 3.0e-4, friction_walk_std: 3.0e-5}}}
  identified_friction_dither:   # the bundled weights and a standstill dither of 0.25 V (docs/controllers.md)
    base: ../../../scenarios/mpc_ukf_switched_12bit.yaml
    controller: {model: {identify: true}, mpc: {dither_V: 0.25},
                 estimator: {ukf: {estimate_friction: true, friction_init_std: 3.0e-4, friction_walk_std: 3.0e-5}}}
  identified_friction_imm:   # the filter an IMM of each motor held by stiction or free (docs/controllers.md)
    base: ../../../scenarios/mpc_ukf_switched_12bit.yaml
    controller: {model: {identify: true},
                 estimator: {ukf: {friction: karnopp_imm, estimate_friction: true, friction_init_std: 3.0e-4,
                                   friction_walk_std: 3.0e-5}}}
  identified_friction_imm_dither:   # the IMM and the standstill dither together
    base: ../../../scenarios/mpc_ukf_switched_12bit.yaml
    controller: {model: {identify: true}, mpc: {dither_V: 0.25},
                 estimator: {ukf: {friction: karnopp_imm, estimate_friction: true, friction_init_std: 3.0e-4,
                                   friction_walk_std: 3.0e-5}}}
  identified_friction_tuned:
    base: ../../../scenarios/mpc_ukf_switched_12bit.yaml
    controller: {model: {identify: true}, mpc: {R: [1.75e-4, 1.70e-4], Q_arm: [15.1, 22.1]},
                 estimator: {ukf: {estimate_friction: true, friction_init_std: 3.0e-4, friction_walk_std: 3.0e-5,
                                   arm_process_std: 2.51e-3, process_std: 0.145}}}
grid:
  sensors.zero_offset_rad: [0.0, 5.113269e-04, 1.022654e-03]
montecarlo:
  draws: 20
  seed: 4
  vary:
    plant.parameters.M_L: {uniform: [0.0, 0.3]}          # payload [kg]
    plant.parameters.F_c1: {uniform: [0.003, 0.03]}      # Coulomb friction [N m]
    plant.parameters.F_c2: {uniform: [0.003, 0.03]}
    plant.parameters.k1: {scale_uniform: [0.9, 1.1]}     # stiffness +-10 %
    plant.parameters.k2: {scale_uniform: [0.9, 1.1]}
