name: mpc_ukf_switched_12bit
description: "Offset-free MPC fed by the UKF on 12-bit motor encoders (paper 4.2, Figs. 8-9); one amplifier shared by both motors."
duration: 3.0
plant: {fmu: builtin, step: 2.0e-4, parameters: {F_c1: 0.003, F_c2: 0.003}}
sensors: {encoder_bits: 12, zero_offset_rad: 0.0}
trajectory: {kind: extend_retract, alpha_retracted_deg: 70, alpha_extended_deg: 0}
controller:
  kind: mpc
  rate_hz: 1000
  amplifiers: [[1, 2]]    # one amplifier shared by both motors
  mpc: {N: 10, Ns: 3, form: velocity, backend: fast, Q: [100, 80], P: [100, 80], R: [7.0e-5, 8.0e-5],
        Q_arm: [50, 50]}   # the arms in the cost: damps them through sticking motors
  estimator:
    kind: ukf
    ukf: {alpha: 0.5, beta: 2.0, kappa: 0.0, impl: compiled, disturbance_std: 5.0e-4, process_std: 0.3, r_scale: 1.0,
          update_rate: encoder, measurement: interval, friction: karnopp}   # the plant's stick-slip, every encoder sample
specs:
  - {name: line_error, signal: e_line, abs_max: 1.0e-3}
  - {name: abs_error_extended, signal: e_abs, window: [0.9, 1.4], max: 1.0e-5}
  - {name: abs_error_retracted, signal: e_abs, window: [2.3, 2.8], max: 1.0e-5}
