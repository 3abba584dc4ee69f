# Timing honesty: 20 runs of the bundled MPC + UKF (20 encoder offsets over one 12-bit code) on 2
# workers; every run's controller-step p99 (column controller_p99_us of the sweep table) should be
# within 1.5x of the median run's, the first run on each worker included.
#   cosim sweep benchmarks/timing_sweep.yaml --workers 2 --out results/timing_sweep
base: ../scenarios/mpc_ukf_switched_12bit.yaml
grid:
  sensors.zero_offset_rad: [0.000000e+00, 7.669904e-05, 1.533981e-04, 2.300971e-04, 3.067962e-04, 3.834952e-04, 4.601942e-04, 5.368933e-04, 6.135923e-04, 6.902914e-04, 7.669904e-04, 8.436894e-04, 9.203885e-04, 9.970875e-04, 1.073787e-03, 1.150486e-03, 1.227185e-03, 1.303884e-03, 1.380583e-03, 1.457282e-03]
