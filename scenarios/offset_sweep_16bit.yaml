# The bundled MPC + UKF at 16 bits over 8 encoder zero offsets spread evenly over one code.
#   cosim sweep scenarios/offset_sweep_16bit.yaml --out results/offset_sweep_16bit
base: mpc_ukf_switched_16bit.yaml
grid:
  sensors.zero_offset_rad: [0.000000e+00, 1.198422e-05, 2.396845e-05, 3.595267e-05, 4.793690e-05, 5.992112e-05, 7.190535e-05, 8.388957e-05]
