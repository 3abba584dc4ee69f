# Robustness: MPC + UKF (shared amplifier, 12 bit) vs the periodically switched LTI over a
# Monte-Carlo of plant parameters the controllers are not told about (model-plant mismatch), with the
# full-state MPC as the ceiling and the MPC + UKF with the paper's filter (mpc_ukf_before: sigmoid friction, 1 ms point updates, motor-only cost).
# mpc_ukf_told is the MPC + UKF told each draw's true parameters; mpc_ukf_identified identifies each draw's plant
# first (cosim identify's experiments, cached) and runs on what it found, as at commissioning.
#   cosim sweep scenarios/robustness_sweep.yaml --out results/robustness
variants:
  mpc_ukf: {base: mpc_ukf_switched_12bit.yaml}
  mpc_ukf_told: {base: mpc_ukf_switched_12bit.yaml, controller: {model: {from_plant: true}}}         # told the truth
  mpc_ukf_identified: {base: mpc_ukf_switched_12bit.yaml, controller: {model: {identify: true}}}     # commissioned
  mpc_ukf_identified_friction:   # commissioned, and the friction levels tracked from the identified values
    base: mpc_ukf_switched_12bit.yaml
    controller: {model: {identify: true},
                 estimator: {ukf: {estimate_friction: true, friction_init_std: 3.0e-4, friction_walk_std: 3.0e-5}}}
  mpc_ukf_identified_friction_dither:   # the same, with a standstill dither of 0.25 V on the served motor (docs/controllers.md)
    base: mpc_ukf_switched_12bit.yaml
    controller: {model: {identify: true}, mpc: {dither_V: 0.25},
                 estimator: {ukf: {estimate_friction: true, friction_init_std: 3.0e-4, friction_walk_std: 3.0e-5}}}
  mpc_ukf_identified_friction_imm:   # the same, the filter an IMM of each motor held or free (docs/controllers.md)
    base: mpc_ukf_switched_12bit.yaml
    controller: {model: {identify: true},
                 estimator: {ukf: {friction: karnopp_imm, estimate_friction: true, friction_init_std: 3.0e-4,
                                   friction_walk_std: 3.0e-5}}}
  mpc_ukf_identified_friction_imm_dither:   # the IMM and the standstill dither together
    base: mpc_ukf_switched_12bit.yaml
    controller: {model: {identify: true}, mpc: {dither_V: 0.25},
                 estimator: {ukf: {friction: karnopp_imm, estimate_friction: true, friction_init_std: 3.0e-4,
                                   friction_walk_std: 3.0e-5}}}
  mpc_ukf_identified_friction_tuned:   # the same, with the weights tuned against the LTI (docs/examples/mpc_vs_lti_12bit)
    base: mpc_ukf_switched_12bit.yaml
    controller: {model: {identify: true}, mpc: {R: [1.75e-4, 1.70e-4], Q_arm: [15.1, 22.1]},
                 estimator: {ukf: {estimate_friction: true, friction_init_std: 3.0e-4, friction_walk_std: 3.0e-5,
                                   arm_process_std: 2.51e-3, process_std: 0.145}}}
  mpc_ukf_before:
    base: mpc_ukf_switched_12bit.yaml
    controller: {mpc: {Q_arm: [0, 0]}, estimator: {ukf: {update_rate: controller, measurement: point, friction: sigmoid}}}
  mpc_full: {base: mpc_fullstate_switched.yaml}
  lti: {base: lti_switched_12bit.yaml}
montecarlo:
  draws: 20
  seed: 1
  vary:
    plant.parameters.M_L: {uniform: [0.0, 0.3]}          # payload [kg]
    plant.parameters.F_c1: {uniform: [0.003, 0.03]}      # Coulomb friction [N m]
    plant.parameters.F_c2: {uniform: [0.003, 0.03]}
    plant.parameters.k1: {scale_uniform: [0.9, 1.1]}     # stiffness +-10 %
    plant.parameters.k2: {scale_uniform: [0.9, 1.1]}
