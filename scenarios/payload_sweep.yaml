# The plant's payload anywhere in 0-0.3 kg while the controller's model assumes 0.15 kg, at
# nominal stiffness and with both transmissions 10 % softer or stiffer (33 runs, bundled MPC + UKF, 12 bit).
#   cosim sweep scenarios/payload_sweep.yaml --out results/payload_sweep
base: mpc_ukf_switched_12bit.yaml
variants:
  k_nominal: {}
  k_0.9: {plant: {parameters: {k1: 1.8e4, k2: 1.08e4}}}
  k_1.1: {plant: {parameters: {k1: 2.2e4, k2: 1.32e4}}}
grid:
  plant.parameters.M_L: [0.0, 0.03, 0.06, 0.09, 0.12, 0.15, 0.18, 0.21, 0.24, 0.27, 0.3]
