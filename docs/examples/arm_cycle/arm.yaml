# The two-axis arm's extend and hold, judged at 10 um in the hold: the switched LTI on one amplifier.
name: arm_cycle
duration: 1.6
plant:
  fmu: builtin
  step: 0.0002
sensors:
  encoder_bits: 12
trajectory:
  kind: segments
  start:
    R: 0.455
    phi_deg: 180
  segments:
  - name: out
    duration: 0.9
    R: 0.85
    phi_deg: 180
  - name: hold
    duration: 0.5
controller:
  kind: lti
  amplifiers:
  - - 1
    - 2
specs:
- name: hold_error
  signal: e_abs
  window:
    segment: hold
  max: 1.0e-05
