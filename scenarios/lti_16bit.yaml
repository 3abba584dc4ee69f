name: lti_16bit
description: "Industrial LTI baseline (paper 4.1), one amplifier per motor, 16-bit encoders."
duration: 3.0
plant: {fmu: builtin, step: 2.0e-4, parameters: {F_c1: 0.003, F_c2: 0.003}}
sensors: {encoder_bits: 16, zero_offset_rad: 0.0}
trajectory: {kind: extend_retract, alpha_retracted_deg: 70, alpha_extended_deg: 0}
controller:
  kind: lti
  rate_hz: 5000          # the paper's sampling rate, for which the tuning holds
  amplifiers: [[1], [2]]  # one amplifier per motor
  lti: {kp: [1.26, 0.81], integrator_hz: 2.5, lead_zero_hz: 3.0, lead_pole_hz: 75.0,
        notch_hz: 48.5, notch_zeta_zero: 0.05, notch_zeta_pole: 0.3, lowpass_hz: 150.0, lowpass_zeta: 0.7}
specs:
  - {name: line_error, signal: e_line, abs_max: 1.0e-3}
  - {name: abs_error_extended, signal: e_abs, window: [0.9, 1.4], max: 1.0e-5}
  - {name: abs_error_retracted, signal: e_abs, window: [2.3, 2.8], max: 1.0e-5}
