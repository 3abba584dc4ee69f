name: scara4_pick_place
description: >-
  Pick and place on the four-axis SCARA with two amplifiers: the arm motors share one, the lift and the wrist the
  other. The paper's extend and retract, the hand turning 90 degrees and back during them; in each dwell the lift
  descends 20 mm, holds and rises. Offset-free LTV MPC with the UKF on the four encoders, the payload one of
  the filter's states.
duration: 3.2
plant:
  model: scara4
  fmu: builtin
sensors:
  encoder_bits: [12, 12, 16, 16]   # arm motors 12 bit; lift and wrist 16 bit
trajectory:
  kind: segments
  start: {R: 0.455, phi_deg: 180, z: 0.02, psi_deg: 0}
  segments:
    - {name: start, duration: 0.1}
    - {name: extend, duration: 0.9, R: 0.85, phi_deg: 180, psi_deg: 90}
    - {name: place_descent, duration: 0.15, z: 0.0}
    - {name: place_dwell, duration: 0.3}
    - {name: place_rise, duration: 0.15, z: 0.02}
    - {name: retract, duration: 0.9, R: 0.455, phi_deg: 180, psi_deg: 0}
    - {name: pick_descent, duration: 0.15, z: 0.0}
    - {name: pick_dwell, duration: 0.3}
    - {name: pick_rise, duration: 0.15, z: 0.02}
controller:
  kind: mpc
  rate_hz: 1000
  amplifiers: [[1, 2], [3, 4]]    # the arm motors share one amplifier, the lift and the wrist the other
  mpc:
    N: 10
    Ns: 2                                 # 16 sequences per sample: the four-motor solve in its budget
    Q: [100, 80, 5, 100]
    R: [7.0e-5, 8.0e-5, 1.0e-4, 1.0e-3]   # the wrist's increments dearer: its kicks ring the hand at 28 Hz
    Q_arm: [50, 50, 20, 200]              # the joints in the cost: the arms, the carriage behind the belt, the hand
  estimator:                             # output feedback from the four encoders
    kind: ukf
    ukf:
      estimate_payload: true               # the hand's inertia follows the payload: its modes move with it
      payload_walk_std: 0.015              # kg per sqrt(s): the payload changes only between picks
specs:
  - {name: extend_line, signal: e_line, window: {segment: extend}, abs_max: 1.0e-3}
  - {name: retract_line, signal: e_line, window: {segment: retract}, abs_max: 1.0e-3}
  - {name: place_xy, signal: e_abs, window: {segment: place_dwell}, max: 1.0e-5}
  - {name: place_z, signal: e_z, window: {segment: place_dwell}, abs_max: 1.0e-5}
  - {name: pick_xy, signal: e_abs, window: {segment: pick_dwell}, max: 1.0e-5}
  - {name: pick_z, signal: e_z, window: {segment: pick_dwell}, abs_max: 1.0e-5}
