# The shortest cycle of arm.yaml per wiring (one amplifier for both motors, or one each).
#   cosim cycle docs/examples/arm_cycle/cycle.yaml --out results/arm_cycle --workers 2
base: arm.yaml
wirings: partitions
cases:
  offsets: 2
  payloads:
  - 0.15
scales:
  slowest: 1.0
  fastest: 0.3
  coarse: 4
  tolerance: 0.05
