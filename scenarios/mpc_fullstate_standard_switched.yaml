name: mpc_fullstate_standard_switched
description: "Standard (not offset-free) LTV MPC, one shared amplifier, full state: the paper's Fig. 6 'NF' curve."
duration: 3.0
plant: {fmu: builtin, step: 2.0e-4, parameters: {F_c1: 0.003, F_c2: 0.003}}
sensors: {encoder_bits: 12, zero_offset_rad: 0.0}
trajectory: {kind: extend_retract, alpha_retracted_deg: 70, alpha_extended_deg: 0}
controller:
  kind: mpc
  rate_hz: 1000
  amplifiers: [[1, 2]]    # one amplifier shared by both motors
  mpc: {N: 10, Ns: 3, form: standard, backend: fast, Q: [100, 80], P: [100, 80], R: [7.0e-5, 8.0e-5]}
  estimator: {kind: full_state}
  model: {}
specs:
  - {name: line_error, signal: e_line, abs_max: 1.0e-3}
  - {name: abs_error_extended, signal: e_abs, window: [0.9, 1.4], max: 1.0e-5}
  - {name: abs_error_retracted, signal: e_abs, window: [2.3, 2.8], max: 1.0e-5}
