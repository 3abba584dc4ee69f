name: vendor_demo_fmi3
description: "The switched LTI on a vendor-style FMI 3.0 plant: other variable names, angles in degrees, through a mapping."
duration: 3.0
plant:
  fmu: "builtin:vendor-demo"   # built on demand, like `cosim build-fmu --fmi 3 --variant vendor-demo`
  fmi: 3
  step: 2.0e-4
  parameters: {F_c1: 0.003, F_c2: 0.003}
  variables: {u1: Amp.cmd1, u2: Amp.cmd2, theta1: Arm.q1, theta2: Arm.q2, theta_m1: Motor1.phi, theta_m2: Motor2.phi,
              dtheta1: Arm.qd1, dtheta2: Arm.qd2, dtheta_m1: Motor1.w, dtheta_m2: Motor2.w}
sensors: {encoder_bits: 12, zero_offset_rad: 0.0}
trajectory: {kind: extend_retract, alpha_retracted_deg: 70, alpha_extended_deg: 0}
controller:
  kind: lti
  rate_hz: 5000
  amplifiers: [[1, 2]]    # one amplifier shared by both motors
specs:
  - {name: line_error, signal: e_line, abs_max: 1.0e-3}
  - {name: abs_error_extended, signal: e_abs, window: [0.9, 1.4], max: 1.0e-5}
  - {name: abs_error_retracted, signal: e_abs, window: [2.3, 2.8], max: 1.0e-5}
