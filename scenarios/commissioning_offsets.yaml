# The commissioning demo's plant wherever the set point falls in a 12-bit encoder code: 8 zero offsets
# spread over one code, the MPC + UKF on the model given by --overlay (identified.yaml from cosim identify).
#   cosim sweep scenarios/commissioning_offsets.yaml --overlay results/commissioning/identified.yaml
base: commissioning_demo.yaml
grid:
  sensors.zero_offset_rad: [0.0, 1.9175e-4, 3.835e-4, 5.7524e-4, 7.6699e-4, 9.5874e-4, 1.15049e-3, 1.34223e-3]
