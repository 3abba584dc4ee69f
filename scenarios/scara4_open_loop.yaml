name: scara4_open_loop
description: >-
  The four-axis SCARA's first run, open loop: the reference's feedforward voltages move the arm and hold the lift
  against gravity; a 10 ms brake test drops the lift's voltage to zero and the wrist gets a slow nudge past its
  breakaway. No feedback: what a new plant FMU is run with before any controller.
duration: 0.6
plant:
  model: scara4            # the four-axis plant: theta1, theta2, the lift z and the wrist psi
  fmu: builtin             # built on demand, like `cosim build-fmu --model scara4`
sensors:
  encoder_bits: [12, 12, 16, 16]   # arm motors 12 bit; lift and wrist 16 bit (their finer code, see the docs)
trajectory: {kind: extend_retract, alpha_retracted_deg: 70, alpha_extended_deg: 0}
controller:
  kind: open_loop
  amplifiers: [[1], [2], [3], [4]]   # one amplifier per motor
  open_loop:
    feedforward: true      # add u*: the arm's move and the lift's holding voltage (0.531 V)
    u:
      u3: {steps: [[0.0, 0.0], [0.3, -0.5313], [0.31, 0.0]]}     # brake test: the holding voltage off for 10 ms
      u4: {ramp: [[0.0, 0.0], [0.35, 0.05], [0.6, 0.0]]}          # the wrist: 50 mV up and back
specs:
  - {name: lift_held, signal: e_z, window: [0.0, 0.3], max: 1.0e-6}        # stiction and u* hold it still
  - {name: lift_sag, signal: e_z, abs_max: 1.0e-3}                        # the brake test's drop within 1 mm
  - {name: wrist_nudge, signal: e_hand, abs_max: 0.05}
